"""A campaign's processes and files whatever happens to it: killed with SIGKILL it leaves no worker
and no resource tracker behind; interrupted (SIGINT) and resumed, or re-reported, it writes
``runs.parquet`` byte for byte as an uninterrupted run does.

Every campaign here is a real ``python -m auvmpc campaign`` process with a small spec (short runs of
the fast baseline controller); waits poll the journal and /proc with generous deadlines.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

SPEC = """
[campaign]
name = "lifecycle"
seed = 5
scenarios = ["paper-none"]
duration = 21.0

[[controller]]
name = "tsmc"
[[controller]]
name = "dlmpc"

[sample]
count = {count}
[sample.params]
"initial.eta[1]" = { dist = "uniform", low = 4.0, high = 6.0 }
"""

DEADLINE = 120.0  # s: for anything to happen on a machine shared with other jobs
INTERRUPT_ATTEMPTS = 5  # campaigns started to be interrupted mid-way (see the resume test)
RESUME_COUNT = 12  # samples of the resumed campaign: 24 runs, so that there is time to interrupt it after 3
RESUME_RUNS = 2 * RESUME_COUNT


def _spec(tmp_path: Path, count: int = 4) -> Path:
    p = tmp_path / "lifecycle.toml"
    p.write_text(SPEC.replace("{count}", str(count)), encoding="utf-8")
    return p


def _cmd(spec: Path, out: Path, workers: int, *extra: str) -> list[str]:
    return [sys.executable, "-m", "auvmpc", "campaign", str(spec), "--out", str(out), "--workers", str(workers),
            "--no-progress", "--no-figures", *extra]


def _session(sid: int) -> list[tuple[int, str]]:
    """The live processes of session sid (pid, command line): a campaign started in its own session
    and everything it started."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            fields = stat[stat.rindex(")") + 2:].split()
            state, session = fields[0], int(fields[3])
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, ValueError, IndexError):
            continue
        if session == sid and state != "Z":
            out.append((int(d.name), cmd))
    return out


def _wait_for(pred, what: str, deadline: float = DEADLINE):
    end = time.monotonic() + deadline
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.1)
    raise AssertionError(f"not within {deadline:g} s: {what}")


def _sigint_as_at_a_terminal() -> None:
    """In the child before exec: SIGINT delivered and at its default, as a shell's Ctrl-C finds a
    command. A test runner's worker may hold it blocked or ignored, and both are inherited
    through exec: the campaign then never sees the interrupt and finishes with 0 (what every
    attempt did in make test's two-worker runs; a blocked SIGINT in the parent reproduces it)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _lines(path: Path) -> int:
    return path.read_text().count("\n") if path.is_file() else 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("engine", [[], ["--dask", "local"]], ids=["local-pool", "dask-localcluster"])
def test_sigkill_leaves_no_worker_and_no_resource_tracker(tmp_path: Path, engine: list[str]) -> None:
    spec = _spec(tmp_path)
    sids: list[int] = []
    try:
        for attempt in range(INTERRUPT_ATTEMPTS):
            out = tmp_path / f"killed{attempt}"
            proc = subprocess.Popen(_cmd(spec, out, 2, *engine), stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL, start_new_session=True)
            sids.append(proc.pid)
            _wait_for(lambda: _lines(out / "runs.jsonl") >= 1 or proc.poll() is not None, "a first finished run")
            if proc.poll() is None:
                break
            # it finished all its runs before this process was scheduled again (a loaded
            # machine): nothing to kill mid-run, so another one starts afresh
        sid = proc.pid
        # the pool is up and working: two workers and the resource tracker beside the campaign
        assert proc.poll() is None, "the campaign ended before it could be killed"
        others = [p for p in _session(sid) if p[0] != sid]
        assert sum("spawn_main" in c for _, c in others) == 2 or engine, others
        assert any("resource_tracker" in c for _, c in others), others
        os.kill(sid, signal.SIGKILL)  # the campaign alone, mid-run: not its process group
        proc.wait(timeout=DEADLINE)
        _wait_for(lambda: not _session(sid), "every worker and the resource tracker gone")
    finally:
        for pid, _ in [p for s in sids for p in _session(s)]:  # what this test started and the fix failed to end
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _parquet(out: Path) -> bytes:
    return (out / "runs.parquet").read_bytes()


def test_resumed_and_rereported_campaign_write_the_same_parquet(tmp_path: Path) -> None:
    spec = _spec(tmp_path, RESUME_COUNT)
    whole = tmp_path / "whole"
    subprocess.run(_cmd(spec, whole, 1), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=600)
    reference = _parquet(whole)
    assert len(pq.read_table(whole / "runs.parquet")) == RESUME_RUNS

    # interrupted by a real SIGINT after a few runs (the campaign's own stop: it writes what it has) ...
    for attempt in range(INTERRUPT_ATTEMPTS):
        part = tmp_path / f"part{attempt}"
        proc = subprocess.Popen(_cmd(spec, part, 1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                start_new_session=True, preexec_fn=_sigint_as_at_a_terminal)
        try:
            _wait_for(lambda: _lines(part / "runs.jsonl") >= 3 or proc.poll() is not None, "three finished runs")
            if proc.poll() is None:
                os.kill(proc.pid, signal.SIGINT)
            _, err = proc.communicate(timeout=DEADLINE)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
        # a run takes a fraction of a second: on a loaded machine the campaign can finish every
        # run before this process is scheduled to interrupt it; that attempt interrupted
        # nothing, so another one starts afresh (a campaign deaf to SIGINT fails every attempt)
        if not (proc.returncode == 0 and _lines(part / "runs.jsonl") == RESUME_RUNS):
            break
    assert proc.returncode == 130, err
    n_part = len(pq.read_table(part / "runs.parquet"))
    assert 3 <= n_part < RESUME_RUNS, n_part
    # ... then resumed: the file is byte for byte the uninterrupted one's
    subprocess.run(_cmd(spec, part, 1), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=600)
    assert pq.read_table(part / "runs.parquet").column_names == pq.read_table(whole / "runs.parquet").column_names
    assert _parquet(part) == reference

    # re-reported (the same command on a finished campaign: every row from the journal): the same file
    subprocess.run(_cmd(spec, whole, 1), check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=600)
    assert _parquet(whole) == reference
