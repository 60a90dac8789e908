"""``python -m auvmpc campaign SPEC.toml --out DIR [--workers N] [--dask ADDRESS|local] [--backend sil|hil]``.

Exit status 0 when every run finished (failed runs are results, not errors),
2 for a bad spec or bad arguments, 1 when the engine stopped (finished runs are
kept: the same command resumes), 130 on Ctrl-C (likewise).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path


def add_parser(sub) -> argparse.ArgumentParser:
    c = sub.add_parser("campaign", help="many seeded runs from a spec (docs/campaigns.md): parquet, summary, figures")
    c.add_argument("spec", metavar="SPEC.toml", help="the campaign spec")
    c.add_argument("--out", metavar="DIR", required=True, help="results: runs.parquet, summary.md, figures/, failed/")
    c.add_argument("--workers", type=_workers, default=None, metavar="N",
                   help="worker processes (default: every core; with --dask local the LocalCluster's workers)")
    c.add_argument("--dask", metavar="ADDRESS|local", default=None,
                   help="run through a distributed.Client: a scheduler address (tcp://host:8786) or 'local' "
                        "for a LocalCluster")
    from . import campaign as cp

    c.add_argument("--backend", choices=cp.BACKENDS, default=None,
                   help="sil: in process (default, or the spec's); "
                        + "; ".join(f"{b}: each run through the {t} target (hil_sim/targets.py)"
                                    for b, t in cp.TARGET_BACKENDS.items()))
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.add_argument("--no-figures", action="store_true", help="no figures (runs.parquet and summary.md only)")
    return c


#: Most worker processes per core (--workers).
MAX_WORKERS_PER_CORE = 4


def _workers(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of workers >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a number of workers >= 1, got {text!r}")
    return v


def cmd_campaign(args) -> int:
    from . import campaign as cp
    from .campaign_engine import EngineError, execute, make_engine
    from .campaign_report import report
    from .inputcheck import InputError, check_output_dir

    most = max(MAX_WORKERS_PER_CORE * (os.cpu_count() or 1), 8)
    if args.workers is not None and args.workers > most:
        raise InputError(f"--workers {args.workers}: expected 1 to {most} ({MAX_WORKERS_PER_CORE} per core: more "
                         "processes only compete for the cores)")
    spec = cp.load_spec(args.spec)
    runs = cp.expand(spec, args.backend)
    cp.check_controllers(spec, runs)
    if args.dask is not None and not args.dask:
        raise cp.SpecError("--dask: expected a scheduler address (tcp://HOST:PORT) or 'local'")
    backend = runs[0].backend if runs else spec.backend
    if backend in cp.TARGET_BACKENDS:
        from hil_sim import targets
        from hil_sim.errors import HilError

        try:  # built once here, not by every worker at once
            fw = str(targets.get(cp.TARGET_BACKENDS[backend]).find_firmware(build=True, precision=runs[0].precision))
        except HilError as exc:
            print(f"error: --backend {backend}: {exc}", file=sys.stderr)
            return 1
        for r in runs:
            r.firmware = fw
    check_output_dir("--out", args.out)  # a folder, or one that can be made: before any worker starts
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {args.out}: cannot make the folder: {exc.strerror or exc}") from None
    engine = make_engine(args.workers, args.dask)
    print(f"{spec.name}: {len(runs)} runs ({len(spec.scenarios)} scenarios x {max(1, _grid_size(spec))} grid points "
          f"x {len(spec.controllers)} controllers x {spec.count} samples), backend {backend}, "
          f"engine {engine.name} ("
          + (f"{args.dask}" if args.dask not in (None, "local") else f"{engine.workers} workers") + f") -> {out}/",
          file=sys.stderr)
    code = 0
    try:
        stats = execute(runs, out, engine, progress=not args.no_progress, desc=spec.name)
    except KeyboardInterrupt:
        stats, code = _partial(runs, out), 130
        print("\ninterrupted: the finished runs are kept; rerun the same command to resume", file=sys.stderr)
    except EngineError as exc:
        stats, code = _partial(runs, out), 1
        print(f"error: {exc}", file=sys.stderr)
    except OSError as exc:  # the journal could not be written (a full disk)
        engine.stop()
        raise InputError(f"--out {args.out}: cannot write the journal: {exc.strerror or exc}") from None
    try:
        res = report(spec, runs, stats["records"], out, figures=not args.no_figures and code == 0)
        timing = {k: v for k, v in stats.items() if k != "records"}
        (out / "timing.json").write_text(json.dumps(timing, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    except OSError as exc:  # the disk filled: the journal keeps every finished run
        raise InputError(f"--out {args.out}: cannot write the results: {exc.strerror or exc} (the finished runs "
                         "are in runs.jsonl: rerun the same command to report them)") from None
    rows = res["rows"]
    print(res["summary"].read_text(encoding="utf-8").split("\n## Failed runs")[0].strip())
    nf = sum(1 for r in rows if r["failed"])
    rate = f", {stats['runs_per_s']:.2f} runs/s" if "runs_per_s" in stats else ""
    now = f" ({stats['ran']} run now, {stats['already_done']} already done{rate})" if "ran" in stats else ""
    print(f"\n{len(rows)} of {len(runs)} runs in {out}/runs.parquet{now}; {nf} failed"
          + (f", reproducers in {out}/failed/" if nf else "") + f"; summary {res['summary']}")
    return code


def _grid_size(spec) -> int:
    n = 1
    for _, _, v in spec.grid:
        n *= len(v)
    return n


def _partial(runs, out: Path) -> dict:
    from .campaign_engine import Journal

    have = Journal(out).load()
    return {"records": {r.key: have[r.key] for r in runs if r.key in have}}


#: a single run shows a progress bar when it has at least this many control steps and stderr is a terminal
LONG_RUN_STEPS = 200


@contextlib.contextmanager
def terminal_progress(desc: str, min_steps: int = LONG_RUN_STEPS, force: bool = False
                      ) -> Iterator[Callable[[int, int], None] | None]:
    """A ``progress(done, total)`` callback drawing a tqdm bar of control steps on a terminal (stderr),
    for a long single run; None (no bar) when stderr is not a terminal, unless forced."""
    if not (force or sys.stderr.isatty()):
        yield None
        return
    from tqdm import tqdm

    bar = None

    def progress(done: int, total: int) -> None:
        nonlocal bar
        if total < min_steps:
            return
        if bar is None:
            bar = tqdm(total=total, desc=desc, unit="step", file=sys.stderr, leave=False, dynamic_ncols=True,
                       mininterval=0.5)
        bar.update(done - bar.n)

    try:
        yield progress
    finally:
        if bar is not None:
            bar.close()
