"""make bench-hil: the real-time factor of HIL through the POSIX firmware, side by side with SIL.

For each paper scenario (full duration) in one run: the lockstep of every
plant step, ODOMETRY on every 10th plant step only (--odometry-every 10, the
same commands), and in-process SIL with the thruster option. Prints simulated
seconds per wall second of the loop (set-up not counted) and the ratio of
HIL's wall time to SIL's; writes out/bench/hil.json. The aim is a
real-time factor of at least 100 for the every-step lockstep.

    .venv/bin/python bench/hil_bench.py [--out out/bench/hil.json] [--scenario NAME ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "host"))

from auvmpc import scenarios
from auvmpc import sil as host_sil

from hil_sim import HilConfig, run
from hil_sim.firmware import find_posix_firmware

SCENARIOS = ("paper-none", "paper-current", "paper-random")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(REPO / "out" / "bench" / "hil.json"))
    p.add_argument("--scenario", action="append", choices=SCENARIOS, help="default: all three")
    args = p.parse_args(argv)
    fw = str(find_posix_firmware())
    rows = []
    print("| scenario | HIL every step | HIL --odometry-every 10 | SIL --thrusters | HIL/SIL wall time |")
    print("|---|---|---|---|---|")
    for name in args.scenario or SCENARIOS:
        scn = scenarios.load(name)
        every = run(scn, HilConfig(firmware=fw))
        tenth = run(scn, HilConfig(firmware=fw, odometry_every=10))
        for r in (every, tenth):
            if r.error:
                print(f"hil_bench: {name}: {r.error}", file=sys.stderr)
                return 1
        t0 = time.perf_counter()
        host_sil.run(scn, "dlmpc", precision="float", thrusters=0.1)
        sil_s = time.perf_counter() - t0
        sim = every.timing["simulated_s"]
        row = {
            "scenario": name,
            "simulated_s": sim,
            "hil_loop_s": every.timing["loop_s"],
            "hil_rtf": every.timing["real_time_factor"],
            "hil_every10_loop_s": tenth.timing["loop_s"],
            "hil_every10_rtf": tenth.timing["real_time_factor"],
            "sil_thrusters_s": sil_s,
            "sil_thrusters_rtf": sim / sil_s,
            "hil_over_sil": every.timing["loop_s"] / sil_s,
            "roundtrip_ms": every.link["roundtrip_ms"],
            "mean_error_equal": every.metrics["position_error"]["mean"] == tenth.metrics["position_error"]["mean"],
        }
        rows.append(row)
        print(f"| {name} | x{row['hil_rtf']:.0f} | x{row['hil_every10_rtf']:.0f} | x{row['sil_thrusters_rtf']:.0f} "
              f"| {row['hil_over_sil']:.1f} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"rows": rows, "firmware": fw}, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
