"""Campaigns (python -m auvmpc campaign): determinism across workers and engines, resume after
a kill, reproducers of failed runs, the HIL backend against SIL --thrusters, bad specs.

Short runs (25 s of simulated time: 50 control steps, errors counted from 20 s)
keep this quick; every run is still the full closed loop.
"""

from __future__ import annotations

import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from auvmpc import campaign as cp
from auvmpc.campaign_engine import Journal, LocalEngine, execute, make_engine
from auvmpc.campaign_report import report
from auvmpc.cli import main

SPEC = """
[campaign]
name = "small"
seed = 11
scenarios = ["paper-current"]
duration = 25.0

[[controller]]
name = "dlmpc"
[[controller]]
name = "tsmc"

[grid]
"controller.dlmpc.outer.np" = [20, 40]

[sample]
count = 3
[sample.params]
"initial.eta[1]" = { dist = "uniform", low = 4.0, high = 6.0 }
"disturbance.current_ned" = { dist = "polar", speed = [0.0, 0.3], direction = [-3.14159, 3.14159] }
"plant.vehicle.m" = { dist = "normal", mean = 1.0, sd = 0.05, op = "scale" }

[failure]
mean_error = 0.002   # m: above this a run counts as failed (some dlmpc runs, every tsmc run)
"""


def _spec(tmp_path: Path, text: str = SPEC, name: str = "small.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _rows(out: Path) -> list[dict]:
    return pq.read_table(out / "runs.parquet").to_pylist()


def _text(rows) -> str:
    """Rows as text, NaN included (NaN != NaN would make equal rows compare unequal)."""
    return json.dumps(rows, sort_keys=True)


def _run_api(spec_path: Path, out: Path, workers: int, dask: str | None = None) -> dict:
    spec = cp.load_spec(spec_path)
    runs = cp.expand(spec)
    stats = execute(runs, out, make_engine(workers, dask), progress=False)
    return report(spec, runs, stats["records"], out, figures=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, Path]:
    """The small spec through the local pool with 2 workers, by the command line (figures too)."""
    d = tmp_path_factory.mktemp("campaign")
    spec = _spec(d)
    out = d / "two"
    assert main([ "campaign", str(spec), "--out", str(out), "--workers", "2", "--no-progress"]) == 0
    return spec, out


def test_spec_expands_to_twelve_distinct_runs(reference) -> None:
    spec_path, _ = reference
    spec = cp.load_spec(spec_path)
    runs = cp.expand(spec)
    assert len(runs) == 12 and len({r.key for r in runs}) == 12
    # the samples are the same for both controllers and both grid points (common random numbers) ...
    by = {}
    for r in runs:
        by.setdefault(r.sample, set()).add(json.dumps([r.scenario["initial"], r.scenario["disturbance"],
                                                       r.scenario["seed"]]))
    assert all(len(v) == 1 for v in by.values()) and len(by) == 3
    # ... drawn from the campaign seed, not from the run order: another seed, other samples
    other = cp.expand(cp.spec_from_dict({**spec.raw, "campaign": {**spec.raw["campaign"], "seed": 12}}))
    assert other[0].scenario["initial"] != runs[0].scenario["initial"]
    assert runs[0].scenario["plant"]["vehicle"]["m"] == pytest.approx(185.0 * runs[0].columns["sample.plant.vehicle.m"])


def test_same_rows_with_one_and_two_workers_and_dask(reference, tmp_path: Path) -> None:
    spec, two = reference
    one = tmp_path / "one"
    dask = tmp_path / "dask"
    _run_api(spec, one, 1)
    _run_api(spec, dask, 2, "local")  # a real distributed.LocalCluster with 2 worker processes
    ref = _rows(two)
    assert len(ref) == 12
    assert _text(_rows(one)) == _text(ref)
    assert _text(_rows(dask)) == _text(ref)
    # bit for bit: the files themselves
    assert (one / "runs.parquet").read_bytes() == (two / "runs.parquet").read_bytes()
    assert (dask / "runs.parquet").read_bytes() == (two / "runs.parquet").read_bytes()
    # and the results are not trivially equal: the samples and controllers differ
    assert len({r["mean_error"] for r in ref}) >= 6
    assert all(r["error"] is None and r["hard_violations"] == 0 for r in ref)
    for f in ("summary.md", "figures/error-cdf.png", "figures/failures.png", "figures/grid-heatmap.png"):
        assert (two / f).is_file(), f


def test_resume_after_a_kill_half_way(reference, tmp_path: Path) -> None:
    spec, two = reference
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "auvmpc", "campaign", str(spec), "--out", str(out), "--workers", "1",
           "--no-progress", "--no-figures"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    journal = out / "runs.jsonl"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.is_file() and journal.read_text().count("\n") >= 5:
                break
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its pool worker, mid-run
        proc.wait(timeout=60)
    before = Journal(out).load()
    assert 5 <= len(before) < 12, len(before)
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "2", "--no-progress", "--no-figures"]) == 0
    lines = [json.loads(x) for x in journal.read_text().splitlines()]
    keys = [x["key"] for x in lines]
    assert len(keys) == 12 and len(set(keys)) == 12  # every run once: the finished ones were not run again
    rows = _rows(out)
    assert _text(rows) == _text(_rows(two))
    for k, rec in before.items():
        assert _text(next(x for x in lines if x["key"] == k)["row"]) == _text(rec["row"])  # unchanged


def test_failed_run_reproducer_gives_the_same_metrics(reference, tmp_path: Path) -> None:
    _, out = reference
    rows = _rows(out)
    failed = [r for r in rows if r["failed"]]
    assert failed and all(r["failure"] == "error" for r in failed)
    assert all(r["mean_error"] > 0.002 for r in failed)
    assert all(r["mean_error"] <= 0.002 for r in rows if not r["failed"])
    files = sorted((out / "failed").glob("*.toml"))
    assert len(files) == len(failed)
    for row in (failed[0], failed[-1]):  # a dlmpc and a tsmc run (the order is the spec's)
        f = next(p for p in files if p.name.startswith(f"{row['run_index']:05d}-"))
        line = next(x for x in f.read_text().splitlines() if x.startswith("# run it alone: "))
        argv = shlex.split(line.removeprefix("# run it alone: "))
        assert argv[:3] == ["python", "-m", "auvmpc"]
        js = tmp_path / f"{row['run_index']}.json"
        r = subprocess.run([sys.executable, *argv[1:], "--json", str(js)], capture_output=True, text=True,
                           check=False, timeout=300)
        assert r.returncode == 0, r.stderr
        m = json.loads(js.read_text())["metrics"]
        assert m["position_error"]["mean"] == row["mean_error"]
        assert m["position_error"]["max"] == row["max_error"]
        assert m["qp"].get("inner", {}).get("iterations_mean", math.nan) == row["qp_inner_iter_mean"] or \
            row["controller_name"] == "tsmc"


def test_failure_flags() -> None:
    base = {"error": None, "error_kind": None, "mean_error": 0.01, "max_error": 0.02, "final_error": 0.01,
            "hard_violations": 0, "qp_outer_held": 0, "qp_inner_held": 0}
    lim = dict(cp.FAILURE_DEFAULTS)
    assert not cp.failure_flags(base, lim)["failed"]
    assert cp.failure_flags({**base, "max_error": 6.0}, lim)["failure"] == "runaway"
    assert cp.failure_flags({**base, "mean_error": math.nan}, lim)["failure"] == "nan"
    assert cp.failure_flags({**base, "error": "RuntimeError: non-finite tau", "error_kind": "nan",
                             "mean_error": math.nan}, lim)["failure"] == "nan"
    assert cp.failure_flags({**base, "error": "firmware exited", "error_kind": "firmware_exited"},
                            lim)["failure"] == "run"
    assert cp.failure_flags({**base, "hard_violations": 2}, lim)["failure"] == "constraint"
    assert cp.failure_flags({**base, "qp_inner_held": 1}, lim)["failure"] == "held_qp"
    assert not cp.failure_flags({**base, "qp_inner_held": 1}, {**lim, "held_qp": 1.0})["failed"]
    assert cp.failure_flags({**base, "mean_error": 0.3}, {**lim, "mean_error": 0.2})["failure"] == "error"
    # a HIL row has no QP statistics (-1): not a held QP
    assert not cp.failure_flags({**base, "qp_outer_held": -1, "qp_inner_held": -1}, lim)["failed"]


HIL_SPEC = """
[campaign]
name = "hil-two"
seed = 3
scenarios = ["paper-current"]
duration = 25.0
precision = "float"
thrusters = 0.1

[[controller]]
name = "dlmpc"

[sample]
count = 2
[sample.params]
"initial.eta[1]" = { dist = "uniform", low = 4.0, high = 6.0 }
"""


def test_hil_backend_matches_sil_thrusters(tmp_path: Path) -> None:
    spec = _spec(tmp_path, HIL_SPEC, "hil.toml")
    hil, sil = tmp_path / "hil", tmp_path / "sil"
    assert main(["campaign", str(spec), "--out", str(hil), "--backend", "hil", "--workers", "2",
                 "--no-progress", "--no-figures"]) == 0
    assert main(["campaign", str(spec), "--out", str(sil), "--backend", "sil", "--workers", "1",
                 "--no-progress", "--no-figures"]) == 0
    h, s = _rows(hil), _rows(sil)
    assert len(h) == len(s) == 2
    for a, b in zip(h, s):
        assert a["backend"] == "hil" and b["backend"] == "sil" and a["error"] is None, a["error"]
        assert a["sample.initial.eta[1]"] == b["sample.initial.eta[1]"] and a["seed"] == b["seed"]
        # the HIL parity bound (docs/hil.md, test_hil_run): mean error within 1 % of SIL --thrusters
        assert abs(a["mean_error"] - b["mean_error"]) / b["mean_error"] < 0.01, (a["mean_error"], b["mean_error"])
    assert h[0]["mean_error"] != h[1]["mean_error"]  # two different starts


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "pid"\n',
         ["controller[0].name", "'pid'", "expected one of"]),
        ('[campaign]\nscenarios = ["nowhere"]\n[[controller]]\nname = "dlmpc"\n',
         ["campaign.scenarios", "'nowhere'", "expected one of"]),
        ('[campaign]\nscenarios = ["paper-none"]\nsede = 1\n[[controller]]\nname = "dlmpc"\n',
         ["campaign.sede", "no such key"]),
        (('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
         '[sample.params]\n"initial.eta[1]" = { dist = "uniform", low = 2.0, high = 1.0 }\n'),
         ["sample.params.initial.eta[1].high", "1.0", "expected a number >= low"]),
        (('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
         '[sample.params]\n"initial.eta[1]" = { dist = "gamma" }\n'),
         ["sample.params.initial.eta[1].dist", "'gamma'", "expected one of"]),
        (('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
         '[grid]\n"initial..eta" = [1]\n'), ["grid.initial..eta", "expected a dotted key path"]),
        (('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
         '[grid]\n"disturbance.current_ned" = [[0.1, 0.2]]\n'),
         ["disturbance.current_ned", "[0.1, 0.2]", "expected a list of 3 finite numbers"]),
        (('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
         '[grid]\n"controller.dlmpc.outer.np" = [40, 400]\n'),
         ["controller.dlmpc", "400", "expected", "AUVMPC_NP_MAX"]),
        ('[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n[failure]\nrunaway = -1\n',
         ["failure.runaway", "-1", "expected a number >= 0"]),
        ('[campaign]\nscenarios = ["paper-none"]\n', ["key 'controller' is missing"]),
    ],
)
def test_bad_spec_gives_one_line(tmp_path: Path, capsys, text: str, words: list[str]) -> None:
    spec = _spec(tmp_path, text, "bad.toml")
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"error: {spec}"), err
    for w in words:
        assert w in err, (w, err)
    assert not (out / "runs.jsonl").exists()  # nothing ran


def test_hil_backend_refuses_the_baselines(tmp_path: Path, capsys) -> None:
    spec = _spec(tmp_path, '[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "tsmc"\n', "b.toml")
    assert main(["campaign", str(spec), "--out", str(tmp_path / "o"), "--backend", "hil"]) == 2
    err = capsys.readouterr().err
    assert "expected dlmpc" in err and str(spec) in err


def test_local_engine_is_the_default(tmp_path: Path) -> None:
    e = make_engine(None, None)
    assert isinstance(e, LocalEngine) and e.workers == (os.cpu_count() or 1)


def test_long_single_run_progress(capsys) -> None:
    """sil.run's progress hook drives the bar `python -m auvmpc sil` shows on a terminal."""
    from auvmpc import scenarios, sil
    from auvmpc.campaign_cli import terminal_progress

    seen = []
    with terminal_progress("paper-none / tsmc", min_steps=10, force=True) as bar:
        sil.run(scenarios.load("paper-none"), "tsmc", duration=30.0,
                progress=lambda d, n: (seen.append((d, n)), bar(d, n)))
    assert seen[0] == (1, 60) and seen[-1] == (60, 60) and len(seen) == 60
    assert "paper-none / tsmc" in capsys.readouterr().err
    with terminal_progress("x") as none:  # not a terminal: no bar
        assert none is None


def test_input_plot_bounds() -> None:
    """The bounds drawn on the single-run input and velocity plots are the run's own hard bounds."""
    from auvmpc import scenarios, sil
    from auvmpc.controllers import TAU_MAX
    from auvmpc.plots import nu_cmd_bounds, tau_bounds

    r = sil.run(scenarios.load("paper-none"), "dlmpc", duration=21.0)
    lo, hi = tau_bounds(r)
    assert list(hi) == list(r.config["settings"]["inner"]["u_max"]) and list(lo) == list(r.config["settings"]["inner"]["u_min"])
    assert list(nu_cmd_bounds(r)[1]) == list(r.config["settings"]["outer"]["u_max"])
    t = sil.run(scenarios.load("paper-none"), "tsmc", duration=21.0)
    assert list(tau_bounds(t)[1]) == list(TAU_MAX) and nu_cmd_bounds(t) is None


def test_hil_backend_refuses_what_the_firmware_would_before_any_worker(tmp_path: Path, capsys) -> None:
    """A setting the firmware's parameter check refuses stops a HIL campaign before it starts (not as
    a failed run per worker, each having started a firmware)."""
    spec = _spec(tmp_path, '[campaign]\nscenarios = ["paper-none"]\n[[controller]]\nname = "dlmpc"\n'
                 '[set]\n"controller.dlmpc.outer.q" = [1.0, 1.0, 1.0, 1.0, 1.0]\n'
                 '[grid]\n"controller.dlmpc.outer.q[0]" = [1.0, 1e10]\n', "q.toml")
    out = tmp_path / "o"
    assert main(["campaign", str(spec), "--out", str(out), "--backend", "hil", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "MPC_O_Q_X" in err and "1e+10" in err and "the firmware's range" in err
    assert not (out / "runs.jsonl").exists()
