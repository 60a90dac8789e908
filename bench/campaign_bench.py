"""Campaign throughput (make bench-campaign, part of make bench; never pass/fail).

The paper's 9 runs (Tables 2-4: designed MPC in paper mode not told the
current, conventional MPC in paper mode, TSMC; three scenarios) x 20 seeds,
through the local pool with 1 and 2 workers and a Dask LocalCluster with 2
workers, one after the other in this process. Prints runs per second, the
speed-up and scaling efficiency of 2 workers over 1, Dask against the local
pool, and each engine's overhead per run (wall the workers spent outside the
run function); checks that the three tables are the same bit for bit.

Runs are shortened to --duration s (default 60 s; errors count from 20 s as
in the paper) so that the benchmark takes minutes on a shared machine; the
per-run cost scales with the duration, the engine's overhead does not.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "host"))

from auvmpc import campaign as cp
from auvmpc.campaign_engine import execute, make_engine
from auvmpc.campaign_report import build_rows, write_parquet


def spec(duration: float, seeds: int) -> cp.Spec:
    return cp.spec_from_dict({
        "campaign": {"name": "bench", "seed": 2026, "duration": duration,
                     "scenarios": ["paper-none", "paper-current", "paper-random"]},
        "controller": [
            {"name": "dlmpc", "mode": "paper", "told": False, "label": "designed MPC, paper mode"},
            {"name": "mpc", "mode": "paper", "label": "conventional MPC, paper mode"},
            {"name": "tsmc", "label": "TSMC"},
        ],
        "sample": {"count": seeds},
    }, "bench/campaign_bench.py")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated s per run (default 60)")
    ap.add_argument("--seeds", type=int, default=20, help="seeds per cell (default 20)")
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    args = ap.parse_args()
    sp = spec(args.duration, args.seeds)
    runs = cp.expand(sp)
    print(f"campaign bench: {len(runs)} runs (3 scenarios x 3 controllers x {args.seeds} seeds), "
          f"{args.duration:g} s each")
    res = {}
    tables = {}
    for name, workers, dask in (("local-1", 1, None), ("local-2", 2, None), ("dask-2", 2, "local")):
        with tempfile.TemporaryDirectory(prefix="campaign-bench-") as d:
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            st = execute(runs, Path(d), make_engine(workers, dask), progress=False, desc=name)
            total = time.perf_counter() - t0
            rows = build_rows(sp, runs, st["records"])
            p = write_parquet(sp, rows, Path(d) / "runs.parquet")
            tables[name] = p.read_bytes()
        st.pop("records")
        st["total_s"] = total
        st["load_before"] = load
        res[name] = st
        print(f"  {name:8} {st['runs_per_s']:6.2f} runs/s  ({st['elapsed_s']:.1f} s for the runs, engine start "
              f"{st['engine_start_s']:.1f} s, overhead {1e3 * st['overhead_per_run_s']:.0f} ms per run, "
              f"{st['run_wall_s'] / st['ran'] * 1e3:.0f} ms in the run function per run, of which "
              f"{100 * st['run_cpu_s'] / st['run_wall_s']:.0f} % on a core; load {st['load_before']:.1f})")
    r1, r2, rd = (res[k]["runs_per_s"] for k in ("local-1", "local-2", "dask-2"))
    ratios = {
        "speedup_2_over_1": r2 / r1,
        "scaling_efficiency_2": r2 / (2 * r1),
        "dask_over_local_2": rd / r2,
        "dask_over_local_2_with_start": (len(runs) / res["dask-2"]["total_s"]) / (len(runs) / res["local-2"]["total_s"]),
        "overhead_per_run_over_run_local_2": res["local-2"]["overhead_per_run_s"]
        / (res["local-2"]["run_wall_s"] / res["local-2"]["ran"]),
        "overhead_per_run_over_run_dask_2": res["dask-2"]["overhead_per_run_s"]
        / (res["dask-2"]["run_wall_s"] / res["dask-2"]["ran"]),
    }
    # what the cores gave: CPU time in the run function per wall second of the campaign, over the workers
    ratios["cpu_share_local_1"] = res["local-1"]["run_cpu_s"] / res["local-1"]["elapsed_s"]
    ratios["cpu_share_local_2"] = res["local-2"]["run_cpu_s"] / (2 * res["local-2"]["elapsed_s"])
    ratios["cpu_share_dask_2"] = res["dask-2"]["run_cpu_s"] / (2 * res["dask-2"]["elapsed_s"])
    # the same rates per CPU second: what the engines would give on idle cores
    ratios["cpu_rate_2_over_1"] = (res["local-1"]["run_cpu_s"] / res["local-1"]["ran"]) / (
        res["local-2"]["run_cpu_s"] / res["local-2"]["ran"])
    same = tables["local-1"] == tables["local-2"] == tables["dask-2"]
    print(f"  2 workers / 1: x{ratios['speedup_2_over_1']:.2f} (scaling efficiency "
          f"{100 * ratios['scaling_efficiency_2']:.0f} %; aim x1.8)")
    print(f"  Dask / local pool, 2 workers: {ratios['dask_over_local_2']:.3f} over the runs, "
          f"{ratios['dask_over_local_2_with_start']:.3f} with the engines' start (aim >= 0.9)")
    print(f"  overhead per run / run time: local {ratios['overhead_per_run_over_run_local_2']:.3f}, "
          f"Dask {ratios['overhead_per_run_over_run_dask_2']:.3f}")
    print(f"  share of a core each worker got in the run function: local-1 {ratios['cpu_share_local_1']:.2f}, "
          f"local-2 {ratios['cpu_share_local_2']:.2f}, dask-2 {ratios['cpu_share_dask_2']:.2f} (1: an idle core)")
    print(f"  runs.parquet identical for the three: {same}")
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"runs": len(runs), "duration": args.duration, "engines": res, "ratios": ratios,
                                   "identical_tables": same}, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        print(f"  wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
