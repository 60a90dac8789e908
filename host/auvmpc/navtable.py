"""The paper's three scenarios with realistic navigation beside the noise-free ones.

``python -m auvmpc.navtable [--out DIR]`` (``make sil-nav``) runs paper-none,
paper-current and paper-random and their ``-nav`` twins (the same scenario
with the [navigation] table of auvmpc.navigation.REALISTIC: noise per axis,
10 Hz, 0.1 s latency) with the designed MPC (ltv preset), the conventional
MPC and the TSMC, double precision (the designed MPC also not told the current), each with the raw navigation and with
the state estimator's estimate (docs/estimator.md), and prints the markdown
table of docs/results.md ("With realistic navigation"); ``--out`` also
writes navtable.json and navtable.md. Deterministic: the same numbers on
every run.
"""

from __future__ import annotations

from typing import Any

import argparse
import json
import sys
from pathlib import Path

from . import scenarios, sil

SCENARIOS = ("paper-none", "paper-current", "paper-random")
#: (controller, label, told): the designed MPC also not told the current (the baselines never are);
#: not told, its current is the estimator's with the estimate (docs/estimator.md), its own without
CONTROLLERS = (("dlmpc", "designed MPC, ltv mode", None), ("dlmpc", "designed MPC, ltv mode, not told", False),
               ("mpc", "conventional MPC, ltv mode", None), ("tsmc", "TSMC", None))


def rows() -> list[dict]:
    out = []
    for name in SCENARIOS:
        for ctl, label, told in CONTROLLERS:
            row: dict[str, Any] = {"scenario": name, "controller": ctl, "label": label, "told": told}
            for key, scn_name, est in (("clean", name, False), ("nav", f"{name}-nav", False),
                                       ("est", f"{name}-nav", True)):
                r = sil.run(scenarios.load(scn_name), ctl, estimate=est, told=told)
                row[key] = r.metrics["position_error"]
                row[f"{key}_violations"] = r.metrics.get("violations")
            out.append(row)
    return out


def markdown(table: list[dict]) -> str:
    lines = ["| scenario | method | noise-free max / mean | navigation, raw: max / mean | "
             "navigation, estimated: max / mean |",
             "|---|---|---|---|---|"]
    for r in table:
        c, n, e = r["clean"], r["nav"], r["est"]
        lines.append(f"| {r['scenario']} | {r['label']} | {c['max']:.4f} / {c['mean']:.4f} m | "
                     f"{n['max']:.4f} / {n['mean']:.4f} m | {e['max']:.4f} / {e['mean']:.4f} m |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m auvmpc.navtable", description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="directory for navtable.json and navtable.md")
    args = ap.parse_args(argv)
    table = rows()
    text = markdown(table)
    print(text, end="")
    if args.out:
        d = Path(args.out)
        d.mkdir(parents=True, exist_ok=True)
        (d / "navtable.json").write_text(json.dumps(table, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        (d / "navtable.md").write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
