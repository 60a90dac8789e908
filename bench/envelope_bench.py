#!/usr/bin/env python3
"""Envelope benchmark: the double-loop MPC against the conventional MPC and TSMC on
seeded random scenarios of auvmpc.envelope, measured in one run (never pass/fail).

* the envelope table: per controller, median, 95th percentile and worst settled error
  (mean position error over the last ``--settle`` s of each run), runaways (a run that
  ever gets more than 5 m further from the reference than it started, or a non-finite
  output), held and fallback samples, hard-constraint violations;
* a lawnmower survey (40 m legs, 10 m spacing, 0.5 m/s, five legs, start on the path,
  no current): worst and mean error after the first 20 s, per controller;
* optionally ``--starts N`` more random starts flown by dlmpc alone (not in the table: with
  the main table's dlmpc runs, their runaways, held and fallback samples and violations; the
  aim is none in 1000);
* ``--estimate``: dlmpc flies the state estimator's estimate in every run, the noise-free
  cases too (their exact state fused at every plant step, the estimator's default figures);
  without it, in the cases with navigation noise only (sil.run's default).

Aims: no runaway in 1000 random starts; dlmpc's median and p95 below TSMC's;
on the survey, dlmpc's worst error below 0.2 m and its mean below TSMC's. The table
prints each aim with the measured ratio; nothing fails.

    envelope_bench.py [--n 210] [--seed 1] [--duration 120] [--settle 30] [--starts 0]
                      [--estimate] [--jobs 1] [--out out/bench/envelope.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "host"))

from auvmpc import envelope as ev
from auvmpc import scenarios, sil

CONTROLLERS = ("dlmpc", "mpc", "tsmc")


def survey_case() -> dict:
    pts = ev.lawnmower([0.0, 0.0], 0.0, 40.0, 10.0, 5, 5.0)
    length = sum(float(np.linalg.norm(np.subtract(b, a))) for a, b in itertools.pairwise(pts))
    duration = float(round(length / 0.5 + 30.0))
    return {
        "name": "survey-lawnmower",
        "description": "lawnmower survey: 5 legs of 40 m, 10 m apart, 0.5 m/s, start on the path",
        "duration": duration,
        "metric_start": 20.0,
        "initial": {"eta": [0.0, 0.0, 5.0, 0.0, 0.0]},
        "trajectory": {"type": "waypoints", "points": pts, "speed": 0.5, "blend": 2.0},
    }


def _run(args: tuple[dict, str, bool]) -> ev.Outcome:
    case, controller, estimate = args
    return ev.run_case(case, controller, estimate=True if estimate and controller == "dlmpc" else None)


def _survey(controller: str) -> dict:
    r = sil.run(scenarios.from_dict(survey_case()), controller)
    pe = r.metrics["position_error"]
    return {"max": pe["max"], "mean": pe["mean"], "held": sum(v["held"] for v in r.metrics.get("qp", {}).values())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=210, help="random scenarios flown by every controller")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--settle", type=float, default=30.0)
    ap.add_argument("--starts", type=int, default=0, help="extra random starts flown by dlmpc (runaways, held QPs, violations)")
    ap.add_argument("--estimate", action="store_true",
                    help="dlmpc flies the state estimator's estimate in every run (the noise-free cases too: "
                         "their exact state fused at every plant step); default: in the noisy cases only")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--out", default=str(REPO / "out" / "bench" / "envelope.json"))
    a = ap.parse_args(argv)
    if a.n < 1 or a.jobs < 1 or a.starts < 0 or not 0 < a.settle < a.duration:
        print("envelope_bench: --n and --jobs must be >= 1, --starts >= 0, 0 < --settle < --duration",
              file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    cases = ev.cases(a.n, a.seed, duration=a.duration, settle=a.settle)
    jobs = [(c, name, a.estimate) for c in cases for name in CONTROLLERS]
    extra = ev.cases(a.n + a.starts, a.seed, duration=a.duration, settle=a.settle)[a.n:]
    jobs += [(c, "dlmpc", a.estimate) for c in extra]
    if a.jobs == 1:
        outs = [_run(j) for j in jobs]
        survey = {name: _survey(name) for name in CONTROLLERS}
    else:
        with ProcessPoolExecutor(max_workers=a.jobs) as pool:
            outs = list(pool.map(_run, jobs, chunksize=4))
            survey = dict(zip(CONTROLLERS, pool.map(_survey, CONTROLLERS)))
    main_outs = outs[: len(cases) * len(CONTROLLERS)]
    table = ev.table(main_outs)
    starts = outs[len(cases) * len(CONTROLLERS):]
    dl = [o for o in main_outs if o.controller == "dlmpc"] + starts
    by_kind = {
        name: {k: float(np.median([o.settled_mean for o in main_outs if o.controller == name and o.trajectory == k]
                                  or [float("nan")]))
               for k in ev.TRAJECTORIES}
        for name in CONTROLLERS
    }
    by_nav = {
        name: {label: float(np.median([o.settled_mean for o in main_outs if o.controller == name and o.noisy == noisy]
                                      or [float("nan")]))
               for label, noisy in (("noise-free", False), ("navigation noise", True))}
        for name in CONTROLLERS
    }
    n_noisy = sum("navigation" in c for c in cases)
    aims = {
        "dlmpc random starts without runaway": {"starts": len(dl), "runaways": int(sum(o.runaway for o in dl)),
                                                "with_navigation_noise": int(sum(o.noisy for o in dl)),
                                                "held_samples": int(sum(o.held for o in dl)),
                                                "runs_with_held": int(sum(o.held > 0 for o in dl)),
                                                "fallback_samples": int(sum(o.fallback for o in dl)),
                                                "violations": int(sum(o.violations for o in dl)),
                                                "estimate": "every run" if a.estimate else "noisy runs",
                                                "worst_settled_m": max(o.settled_mean for o in dl),
                                                "aim": "none in 1000"},
        "median dlmpc / tsmc": table["dlmpc"]["median"] / table["tsmc"]["median"],
        "p95 dlmpc / tsmc": table["dlmpc"]["p95"] / table["tsmc"]["p95"],
        "survey worst dlmpc (m, aim < 0.2)": survey["dlmpc"]["max"],
        "survey mean dlmpc / tsmc": survey["dlmpc"]["mean"] / survey["tsmc"]["mean"],
    }
    wall = time.perf_counter() - t0
    print(f"Envelope: {a.n} random scenarios (seed {a.seed}, {a.duration:g} s, settled error = mean over the "
          f"last {a.settle:g} s), every controller in this run")
    print("| controller | median | p95 | worst | runaways | held samples (runs) | fallback samples | violations |")
    print("|---|---|---|---|---|---|---|---|")
    for name in CONTROLLERS:
        t = table[name]
        print(f"| {name} | {t['median']:.4f} m | {t['p95']:.4f} m | {t['worst']:.4f} m | {t['runaways']} | "
              f"{t['held_samples']} ({t['runs_with_held']}) | {t['fallback_samples']} | {t['violations']} |")
    print("median settled error by trajectory: " + "; ".join(
        f"{name}: " + ", ".join(f"{k} {v:.4f} m" for k, v in by_kind[name].items()) for name in CONTROLLERS))
    print(f"median settled error, noise-free / navigation noise ({len(cases) - n_noisy} / {n_noisy} cases): " + "; ".join(
        f"{name}: {by_nav[name]['noise-free']:.4f} / {by_nav[name]['navigation noise']:.4f} m" for name in CONTROLLERS))
    print("Lawnmower survey (40 m legs, 10 m apart, 0.5 m/s; error after 20 s):")
    for name in CONTROLLERS:
        s = survey[name]
        print(f"  {name}: worst {s['max']:.4f} m, mean {s['mean']:.4f} m")
    for k, v in aims.items():
        print(f"  {k}: {v if isinstance(v, dict) else f'{v:.3f}'}")
    print(f"wall {wall:.0f} s, {len(jobs) + len(CONTROLLERS)} runs, {a.jobs} process(es)")
    doc = {
        "seed": a.seed, "n": a.n, "duration": a.duration, "settle": a.settle, "starts": a.starts,
        "estimate": a.estimate,
        "table": table, "median_by_trajectory": by_kind, "median_by_navigation": by_nav, "noisy_cases": n_noisy, "survey": survey, "aims": aims, "wall_s": wall,
        "worst": {name: dataclasses.asdict(max((o for o in main_outs if o.controller == name),
                                               key=lambda o: o.settled_mean)) for name in CONTROLLERS},
        "runaway_cases": [o.name for o in dl if o.runaway],
    }
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(doc, indent=1, default=float) + "\n")
    print(f"wrote {os.path.relpath(a.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
