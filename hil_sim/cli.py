"""Command line of hil_sim.

    python -m hil_sim --target posix|qemu|sil --scenario NAME|FILE.toml
                      [--json OUT] [--tlog FILE] [--gcs udpout:127.0.0.1:14550]
                      [--firmware PATH] [--duration S] [--thruster-tau S]
                      [--esc-rate HZ] [--step-timeout S] [--odometry-every N] [--parity]

Prints the run's table row (designed MPC, max / min / mean position error
after metric_start, as Tables 2-4) and the real-time factor. With --parity the
same scenario also runs in process with the SIL thruster option and the
agreement is printed (docs/hil.md). Exit status 0 on success, 1 when the run
stopped (the message says why; the partial log is still written), 2 for bad
arguments or a bad scenario.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from auvmpc import scenarios
from auvmpc.scenarios import ScenarioError

from .errors import HilError
from .runner import TARGETS, HilConfig, HilResult, run


def parity(hil: HilResult, ref: HilResult) -> dict[str, Any]:
    """How closely a HIL run follows the in-process reference of the same scenario."""
    n = min(len(hil.log["cmd_samples"]), len(ref.log["cmd_samples"]))
    dcmd = np.abs(hil.log["cmd_samples"][:n].astype(int) - ref.log["cmd_samples"][:n].astype(int))
    dtau = np.abs(hil.log["tau_samples"][:n] - ref.log["tau_samples"][:n])
    q = float(hil.config["thrusters"]["quantization_step_N"])
    out: dict[str, Any] = {
        "samples": int(n),
        "cmd_max_abs_diff_counts": int(dcmd.max()) if n else None,
        "cmd_samples_differing": int(np.count_nonzero(dcmd.max(axis=1))) if n else None,
        "tau_max_abs_diff": [float(x) for x in dtau.max(axis=0)] if n else None,
        "quantization_step_N": q,
    }
    if hil.metrics and ref.metrics:
        a = hil.metrics["position_error"]["mean"]
        b = ref.metrics["position_error"]["mean"]
        out["mean_error_hil"] = a
        out["mean_error_sil"] = b
        out["mean_error_rel_diff"] = abs(a - b) / b if b > 0 else math.inf
    return out


def table_row(r: HilResult) -> str:
    if r.metrics is None:
        return f"| {r.scenario} | HIL {r.config['target']} | (no metrics: {r.steps_done} steps) |"
    e = r.metrics["position_error"]
    return (f"| {r.scenario} | HIL {r.config['target']} | {e['max']:.4f} / {e['min']:.4f} / {e['mean']:.4f} m "
            f"| real time x{r.timing['real_time_factor']:.0f} |")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hil_sim", description=__doc__.split("\n\n")[0])
    p.add_argument("--target", choices=TARGETS, default="posix",
                   help="posix: build/posix firmware process; qemu: Cortex-M4F ELF under QEMU; "
                        "sil: in-process reference (SIL with the thruster option)")
    p.add_argument("--scenario", required=True, help="built-in scenario name or a .toml file")
    p.add_argument("--json", metavar="OUT", help="write metrics, config and link statistics as JSON")
    p.add_argument("--tlog", metavar="FILE", help="write the MAVLink stream (both ways) as a .tlog")
    p.add_argument("--gcs", metavar="URL", help="forward MAVLink both ways, e.g. udpout:127.0.0.1:14550")
    p.add_argument("--firmware", metavar="PATH", help="firmware binary (posix) or ELF (qemu)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument("--thruster-tau", type=float, default=0.1, metavar="S",
                   help="first-order time constant of each thruster, s (default 0.1)")
    p.add_argument("--esc-rate", type=float, default=2.0, metavar="HZ",
                   help="esc.Status rate of each ESC on the simulation clock (default 2: once per control step)")
    p.add_argument("--step-timeout", type=float, default=2.0, metavar="S",
                   help="wall-clock wait for each RawCommand before the run stops (default 2)")
    p.add_argument("--odometry-every", type=int, default=1, metavar="N",
                   help="ODOMETRY on every N-th plant step only (default 1: every step); N must divide "
                        "ts / plant.dt. The commands are the same (tau is held between control steps); "
                        "the QEMU target's UARTs carry fewer bytes (docs/pil.md)")
    p.add_argument("--parity", action="store_true", help="also run the in-process reference and compare")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("duration", "thruster_tau", "esc_rate", "step_timeout"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v >= 0 and (v > 0 or name in ("thruster_tau", "esc_rate"))):
            print(f"hil_sim: --{name.replace('_', '-')}: expected a positive number, got {v!r}", file=sys.stderr)
            return 2
    try:
        scn = scenarios.load(args.scenario)
    except ScenarioError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    cfg = HilConfig(target=args.target, firmware=args.firmware, duration=args.duration,
                    thruster_time_constant=args.thruster_tau, esc_status_hz=args.esc_rate,
                    step_timeout=args.step_timeout, tlog=args.tlog, gcs=args.gcs,
                    odometry_every=args.odometry_every)
    try:
        r = run(scn, cfg)
    except ScenarioError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    except HilError as exc:  # set-up failures before the loop
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 1
    doc = r.to_json()
    if args.parity and r.error is None and cfg.target != "sil":
        ref = run(scn, HilConfig(target="sil", duration=args.duration, thruster_time_constant=args.thruster_tau))
        doc["parity"] = parity(r, ref)
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=1, sort_keys=True, default=_jsonable) + "\n", encoding="utf-8")
    print(table_row(r))
    lk = r.link
    if lk:
        rt = lk["roundtrip_ms"]
        print(f"  {r.steps_done} steps, {lk['can']['raw_commands']} RawCommands, "
              f"{lk['can']['esc_status_tx']} esc.Status sent, ODOMETRY->RawCommand p50 {rt['p50']:.3f} ms "
              f"p99 {rt['p99']:.3f} ms; simulated {r.timing['simulated_s']:.1f} s in {r.timing['loop_s']:.2f} s")
    if "parity" in doc:
        p = doc["parity"]
        print(f"  parity vs SIL+thrusters: mean error {p.get('mean_error_hil', float('nan')):.5f} vs "
              f"{p.get('mean_error_sil', float('nan')):.5f} m (rel. diff {p.get('mean_error_rel_diff', float('nan')):.2e}),"
              f" commands differ by at most {p['cmd_max_abs_diff_counts']} count(s) over {p['samples']} samples")
    if r.error is not None:
        print(f"hil_sim: run stopped after {r.steps_done} steps: {r.error}", file=sys.stderr)
        return 1
    return 0


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")
