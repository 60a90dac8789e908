"""Running a campaign's runs: a local process pool or a Dask cluster, one run function.

Results are appended to ``DIR/runs.jsonl`` as they arrive (one JSON line per
run, flushed and synced), so Ctrl-C or a killed worker loses no finished run;
rerunning the same command reads the journal and skips every run whose key
(the hash of its full input) is there. ``DIR/runs.parquet`` is (re)written
from the journal, in the spec's run order, at the end and on an interrupt.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from .campaign import RunInput, run_one

JOURNAL = "runs.jsonl"
#: Times a local pool is rebuilt after a worker died before the campaign stops (finished runs are kept).
POOL_RESTARTS = 3


class EngineError(RuntimeError):
    """The engine could not run the campaign (a cluster unreachable, workers dying); finished runs are kept."""


class Journal:
    """``DIR/runs.jsonl``: one line per finished run, appended and synced as it arrives."""

    def __init__(self, out: Path):
        self.path = Path(out) / JOURNAL
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def load(self) -> dict[str, dict[str, Any]]:
        """key -> record of every complete line (a line cut short by a kill is ignored)."""
        done: dict[str, dict[str, Any]] = {}
        if not self.path.is_file():
            return done
        with self.path.open("r", encoding="utf-8") as f:
            for line in f:
                if not line.endswith("\n"):
                    break  # the last line, cut short
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if isinstance(rec, dict) and isinstance(rec.get("key"), str) and "row" in rec:
                    done.setdefault(rec["key"], rec)
        return done

    def repair(self) -> None:
        """Drop a last line cut short by a kill, so that the next append starts a line."""
        if not self.path.is_file():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            cut = data.rfind(b"\n") + 1
            with self.path.open("r+b") as f:
                f.truncate(cut)

    def append(self, rec: dict[str, Any]) -> None:
        line = json.dumps(rec, sort_keys=True, separators=(",", ":")) + "\n"
        with self.path.open("a", encoding="utf-8") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())


def warm_up(_: int = 0) -> int:
    """Import what a run needs (the simulator, the C library in both precisions) in a worker process,
    so that the engines' start, not the first runs, carries it. Returns the worker's pid."""
    import time

    from . import sil  # noqa: F401
    from .native import load

    load("double")
    load("float")
    time.sleep(0.05)  # long enough that each worker of a pool takes one
    return os.getpid()


#: prctl(2) option: the signal a process gets when its parent dies (linux/prctl.h).
PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int) -> None:
    """Make this process end when ``parent`` (the campaign) does, even by SIGKILL: a pool initializer.

    On Linux, prctl(PR_SET_PDEATHSIG, SIGKILL) through ctypes: the kernel kills this worker the moment
    its parent exits. Elsewhere (or if prctl fails) a daemon thread watches the parent and exits the
    process when it is gone. Either way, a parent that died before this ran is noticed at once.
    With the workers gone, the multiprocessing resource tracker (whose pipe the workers held
    open too) sees end of file and exits as well."""
    armed = False
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:
        import threading

        def watch() -> None:
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, name="auvmpc-parent-watch", daemon=True).start()


def _single_threaded_env() -> None:
    # one simulation per process: no BLAS thread pools competing for the cores
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(v, "1")


class LocalEngine:
    """A process pool over the local cores (spawned workers, one run at a time each)."""

    name = "local"

    def __init__(self, workers: int):
        self.workers = workers
        self.pool: ProcessPoolExecutor | None = None

    def start(self) -> None:
        _single_threaded_env()
        # the workers die with this process (die_with_parent), even when it is killed by SIGKILL
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=get_context("spawn"),
                                        initializer=die_with_parent, initargs=(os.getpid(),))
        for f in [self.pool.submit(warm_up, i) for i in range(self.workers)]:
            f.result()

    def results(self, runs: list[RunInput]) -> Iterator[dict[str, Any]]:
        pending = {r.key: r for r in runs}
        restarts = 0
        while pending:
            assert self.pool is not None
            futs = {self.pool.submit(run_one, r): k for k, r in pending.items()}
            try:
                while futs:
                    done, _ = wait(list(futs), return_when=FIRST_COMPLETED)
                    for f in done:
                        k = futs.pop(f)
                        res = f.result()
                        pending.pop(k, None)
                        yield res
            except BrokenProcessPool:
                restarts += 1
                self.pool.shutdown(wait=False, cancel_futures=True)
                if restarts > POOL_RESTARTS:
                    raise EngineError(f"a worker process died {restarts} times; {len(pending)} runs not done "
                                      "(the finished ones are kept: rerun the same command to resume)") from None
                self.start()

    def stop(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = None


class DaskEngine:
    """The same run function through a ``distributed.Client``: an address, or ``local`` for a LocalCluster."""

    name = "dask"

    def __init__(self, address: str, workers: int):
        self.address = address
        self.workers = workers
        self.client: Any = None
        self.cluster: Any = None
        self.futures: list[Any] = []

    def start(self) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - pinned in requirements.txt
            raise EngineError(f"--dask needs the 'distributed' package: {exc}") from None
        _single_threaded_env()
        if self.address == "local":
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.address, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise EngineError(f"--dask {self.address}: cannot reach the scheduler: {exc}") from None
        try:
            self.client.run(warm_up)  # on every worker
        except Exception as exc:  # noqa: BLE001 - a remote worker without this package
            raise EngineError(f"--dask {self.address}: the workers cannot import auvmpc: "
                              f"{type(exc).__name__}: {exc}") from None

    def results(self, runs: list[RunInput]) -> Iterator[dict[str, Any]]:
        from distributed import as_completed

        assert self.client is not None
        # the key names the run: a resubmitted run is the same task for the scheduler
        self.futures = [self.client.submit(run_one, r, key=f"auvmpc-run-{r.key}", pure=False) for r in runs]
        for fut in as_completed(self.futures):
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - a worker killed too often (KilledWorker), ...
                raise EngineError(f"dask: run {fut.key}: {type(exc).__name__}: {exc} (the finished runs are kept: "
                                  "rerun the same command to resume)") from None
            fut.release()
            yield res

    def stop(self) -> None:
        try:
            if self.client is not None and self.futures:
                self.client.cancel(self.futures)
        except Exception:  # noqa: BLE001, S110 - shutting down
            pass
        for x in (self.client, self.cluster):
            try:
                if x is not None:
                    x.close()
            except Exception:  # noqa: BLE001, S110 - shutting down
                pass
        self.client = self.cluster = None


def make_engine(workers: int | None, dask: str | None):
    n = workers if workers else (os.cpu_count() or 1)
    return DaskEngine(dask, n) if dask else LocalEngine(n)


def execute(
    runs: list[RunInput],
    out: Path,
    engine,
    progress: bool = True,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    desc: str = "campaign",
) -> dict[str, Any]:
    """Run what the journal does not have yet; returns the journal's records of ``runs`` and statistics.

    KeyboardInterrupt propagates after the engine is stopped (every finished run
    is already in the journal).
    """
    from tqdm import tqdm

    journal = Journal(out)
    journal.repair()
    have = journal.load()
    todo = [r for r in runs if r.key not in have]
    stats: dict[str, Any] = {"runs": len(runs), "already_done": len(runs) - len(todo), "ran": 0,
                             "engine": engine.name, "workers": engine.workers}
    bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", desc=desc, disable=not progress,
               file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
    run_wall = run_cpu = 0.0
    t_start = time.perf_counter()
    t_first = t_last = None
    try:
        if todo:
            engine.start()
            t_first = time.perf_counter()
            stats["engine_start_s"] = t_first - t_start
            failures = 0
            for res in engine.results(todo):
                rec = {"key": res["key"], "row": res["row"], "timing": res["timing"]}
                journal.append(rec)
                have[res["key"]] = rec
                stats["ran"] += 1
                run_wall += float(res["timing"].get("wall_s", 0.0))
                run_cpu += float(res["timing"].get("cpu_s", 0.0))
                if res["row"].get("error") is not None:
                    failures += 1
                    bar.set_postfix(errors=failures)
                bar.update(1)
                if on_result is not None:
                    on_result(rec)
            t_last = time.perf_counter()
    finally:
        bar.close()
        engine.stop()
    if t_first is not None and t_last is not None and stats["ran"]:
        elapsed = t_last - t_first
        stats["elapsed_s"] = elapsed
        stats["runs_per_s"] = stats["ran"] / elapsed if elapsed > 0 else math.inf
        stats["run_wall_s"] = run_wall
        stats["run_cpu_s"] = run_cpu  # CPU time of the worker processes in the run function
        # wall the workers spent outside the run function, per run (submit, pickling, scheduling, idle)
        stats["overhead_per_run_s"] = (elapsed * engine.workers - run_wall) / stats["ran"]
    stats["records"] = {r.key: have[r.key] for r in runs if r.key in have}
    return stats


def records_in_order(runs: Iterable[RunInput], records: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    return [records[r.key] for r in runs if r.key in records]
