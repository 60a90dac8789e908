"""What roll does to the 5-DOF controllers: the BlueROV2 Heavy's scenarios (currents as built in)
flown on the 5-DOF plant and on the 6-DOF plant (auvmpc.plant.Plant6), side by side: mean and worst
position error after metric_start, the largest and the mean |roll|, the largest roll moment the
allocation made. Usage: python bench/roll_bench.py [--controllers dlmpc,tsmc] [--thrusters T]."""

from __future__ import annotations

import argparse

import numpy as np
from auvmpc import scenarios, sil, simcore

SCENARIOS = ("bluerov2-spiral", "bluerov2-survey", "bluerov2-station")


def run(name: str, controller: str, dof: int, thrusters: float | None):
    made = []
    real = simcore.make_plant

    def with_dof(*a, **k):
        made.append(real(*a, dof=dof, **k))
        return made[-1]

    simcore.make_plant = with_dof
    try:
        res = sil.run(scenarios.load(name), controller, precision="double", thrusters=thrusters)
    finally:
        simcore.make_plant = real
    m = res.metrics
    phi = np.abs(np.array(getattr(made[0], "phi_log", [0.0])))
    kk = np.abs(np.array(getattr(made[0], "k_log", [0.0])))
    return m["position_error"]["mean"], m["position_error"]["max"], float(phi.max()), float(phi.mean()), float(kk.max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--controllers", default="dlmpc")
    ap.add_argument("--thrusters", type=float, default=None)
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    a = ap.parse_args()
    print("| scenario | controller | plant | mean err (m) | worst err (m) | max roll (rad) | mean roll (rad) | max K (N m) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in a.scenarios.split(","):
        for ctl in a.controllers.split(","):
            for dof in (5, 6):
                me, mx, pmax, pmean, kmax = run(name, ctl, dof, a.thrusters)
                print(f"| {name} | {ctl} | {dof}-DOF | {me:.4f} | {mx:.4f} | {pmax:.4f} | {pmean:.4f} | {kmax:.3f} |",
                      flush=True)


if __name__ == "__main__":
    main()
