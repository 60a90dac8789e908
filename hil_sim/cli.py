"""Command line of hil_sim.

    python -m hil_sim --target NAME (hil_sim/targets.py: posix, qemu, sil, ...) --scenario NAME|FILE.toml
                      [--json OUT] [--plot DIR] [--tlog FILE] [--gcs udpout:127.0.0.1:14550]
                      [--firmware PATH] [--duration S] [--thruster-tau S]
                      [--esc-rate HZ] [--step-timeout S] [--odometry-every N] [--parity]

Prints the run's table row (designed MPC, max / min / mean position error
after metric_start, as Tables 2-4) and the real-time factor. With --parity the
same scenario also runs in process (target sil, given the same ODOMETRY times:
--odometry-every too) and with the SIL thruster option, and the agreement is
printed (docs/hil.md). With --plot the figures of `auvmpc sil
--plot` are drawn from the run's log; on a terminal a progress bar follows
the control steps. Exit status 0 on success, 1 when the run
stopped (the message says why, e.g. a firmware that refused the ODOMETRY; the
partial log is still written), 2 for bad arguments, a bad scenario (the
limits of docs/scenarios.md, and what the firmware's parameter check would
refuse, all before a firmware starts) or an output file that cannot be
written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any

import numpy as np
from auvmpc import scenarios
from auvmpc import sil as host_sil
from auvmpc.inputcheck import (
    InputError,
    check_elf,
    check_option,
    check_output_dir,
    check_output_file,
    check_scenario,
    probe_output_file,
    write_output,
)
from auvmpc.scenarios import ScenarioError

from . import targets
from .errors import HilError
from .runner import HilConfig, HilResult, run

_GCS_URL = re.compile(r"^(udpout|udpin|udp|tcp|tcpin):[A-Za-z0-9.\-]+:([1-9][0-9]{0,4})$")


def parity(hil: HilResult, ref: HilResult, sil_mean_error: float | None = None) -> dict[str, Any]:
    """How closely a HIL run follows the in-process reference (target sil) of the same scenario.

    Sample by sample (each control step): the RawCommand counts, the thrust
    they make per thruster through the run's vehicle's curve (in quantization
    steps: the thrust of one count at full command) and tau = B T(cmd). The
    thrust and tau are what the vehicle feels: a thrust near zero sits either
    side of the deadband, so that a difference of a fraction of a step can be
    twice the deadband in counts. Mean position error after metric_start
    against the reference and, when given, against plain `auvmpc sil
    --thrusters` (sil_mean_error).
    """
    from auvmpc.thrusters import Thrusters

    n = min(len(hil.log["cmd_samples"]), len(ref.log["cmd_samples"]))
    q = float(hil.config["thrusters"]["quantization_step_N"])
    out: dict[str, Any] = {"samples": int(n), "quantization_step_N": q}
    if n:
        ch, cr = hil.log["cmd_samples"][:n], ref.log["cmd_samples"][:n]
        dcmd = np.abs(ch.astype(int) - cr.astype(int))
        thr = Thrusters("double", 0.0, vehicle=hil.config["thrusters"].get("vehicle", "paper"))  # its curve
        dthrust = np.array([np.abs(thr.thrust_of(a) - thr.thrust_of(b)) for a, b in zip(ch, cr)])
        dtau = np.abs(hil.log["tau_samples"][:n] - ref.log["tau_samples"][:n])
        out.update({
            "cmd_max_abs_diff_counts": int(dcmd.max()),
            "cmd_samples_differing": int(np.count_nonzero(dcmd.max(axis=1))),
            "thrust_max_abs_diff_N": float(dthrust.max()),
            "thrust_max_abs_diff_steps": float(dthrust.max() / q),
            "tau_max_abs_diff": [float(x) for x in dtau.max(axis=0)],
            "tau_max_abs_diff_steps": float(dtau.max() / q),
            "within_one_step": bool(dthrust.max() <= q * (1 + 1e-6)),
        })
    if hil.metrics and ref.metrics:
        a = hil.metrics["position_error"]["mean"]
        b = ref.metrics["position_error"]["mean"]
        out["mean_error_hil"] = a
        out["mean_error_reference"] = b
        out["mean_error_rel_diff"] = abs(a - b) / b if b > 0 else math.inf
        if sil_mean_error is not None:
            out["mean_error_sil_thrusters"] = sil_mean_error
            out["mean_error_rel_diff_sil_thrusters"] = abs(a - sil_mean_error) / sil_mean_error
    return out


def table_row(r: HilResult) -> str:
    """The row of Tables 2-4 (designed MPC): max / min / mean position error after metric_start."""
    target = r.config["target"]
    label = f"HIL {target}" if targets.get(target).has_firmware else "SIL --thrusters, firmware's view"
    if r.metrics is None:
        return f"| {r.scenario} | {label} | (no metrics: {r.steps_done} steps) |"
    e = r.metrics["position_error"]
    return (f"| {r.scenario} | {label} | {e['max']:.4f} / {e['min']:.4f} / {e['mean']:.4f} m "
            f"| real time x{r.timing['real_time_factor']:.0f} |")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m hil_sim", description=__doc__.split("\n\n")[0])
    p.add_argument("--target", choices=tuple(targets.TARGETS), default=targets.DEFAULT, help=targets.help_text())
    p.add_argument("--scenario", required=True, help="built-in scenario name or a .toml file")
    p.add_argument("--json", metavar="OUT", help="write metrics, config and link statistics as JSON")
    p.add_argument("--plot", metavar="DIR",
                   help="write the figures of `auvmpc sil --plot` (inputs with their bounds, attitude and velocity, "
                        "the current) as PNG into DIR")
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
    p.add_argument("--precision", choices=("float", "double"), default="float",
                   help="firmware precision: float (build/posix/auvmpc-fw, default) or double "
                        "(build/hil/auvmpc-fw-double); the reference and the thruster chain follow it")
    p.add_argument("--parity", action="store_true",
                   help="also run the in-process reference (target sil) and plain `auvmpc sil --thrusters`, "
                        "and compare (needs a duration beyond the scenario's metric_start)")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["sitl"]:  # real-time SITL with ground stations (hil_sim/sitl.py, docs/sitl.md)
        from .sitl import main as sitl_main

        return sitl_main(argv[1:])
    args = build_parser().parse_args(argv)
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f"hil_sim: --duration: expected a positive number of seconds, got {args.duration!r}", file=sys.stderr)
        return 2
    try:  # the limits of auvmpc.inputcheck.OPTION_LIMITS (the same as `auvmpc sil --thrusters`)
        for name in ("thruster_tau", "esc_rate", "step_timeout"):
            check_option(f"--{name.replace('_', '-')}", name, getattr(args, name))
    except InputError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    if args.firmware is not None and not (Path(args.firmware).is_file() and os.access(args.firmware, os.X_OK)):
        kind = targets.get(args.target).firmware_kind
        print(f"hil_sim: --firmware {args.firmware}: not an existing {kind} file", file=sys.stderr)
        return 2
    gcs = _GCS_URL.match(args.gcs) if args.gcs is not None else None
    if args.gcs is not None and (gcs is None or not 1 <= int(gcs.group(2)) <= 65535):
        print(f"hil_sim: --gcs {args.gcs!r}: expected udpout:HOST:PORT, udpin:HOST:PORT or tcp:HOST:PORT with "
              "PORT 1..65535 (e.g. udpout:127.0.0.1:14550)", file=sys.stderr)
        return 2
    try:
        check_elf("--firmware", args.firmware)
        check_output_file("--json", args.json)
        check_output_file("--tlog", args.tlog)
        check_output_dir("--plot", args.plot)
        probe_output_file("--json", args.json)
        probe_output_file("--tlog", args.tlog)
    except InputError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    if args.odometry_every < 1:
        print(f"hil_sim: --odometry-every: expected an integer >= 1, got {args.odometry_every}", file=sys.stderr)
        return 2
    try:
        scn = scenarios.load(args.scenario)
    except ScenarioError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    duration = scn.duration if args.duration is None else args.duration
    try:
        check_scenario(scn, duration)  # before anything is allocated or started
    except InputError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    if args.parity and duration <= scn.metric_start:
        print(f"hil_sim: --parity: --duration {duration:g} s leaves nothing to compare: errors count from "
              f"metric_start = {scn.metric_start:g} s", file=sys.stderr)
        return 2
    cfg = HilConfig(target=args.target, firmware=args.firmware, duration=args.duration,
                    thruster_time_constant=args.thruster_tau, esc_status_hz=args.esc_rate,
                    step_timeout=args.step_timeout, tlog=args.tlog, gcs=args.gcs,
                    odometry_every=args.odometry_every, precision=args.precision)
    from auvmpc.campaign_cli import terminal_progress

    try:
        with terminal_progress(f"{scn.name} / HIL {args.target}") as progress:
            r = run(scn, cfg, progress=progress)
    except ScenarioError as exc:
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:  # the in-process controller (host/auvmpc/native) is not built
        print(f"hil_sim: the native controller is not built (run `make native`): {exc}", file=sys.stderr)
        return 2
    except HilError as exc:  # set-up failures before the loop
        print(f"hil_sim: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # the --tlog file filled the disk during the run
        what = f"--tlog {args.tlog}" if args.tlog else "an output file"
        print(f"hil_sim: {what}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        return 2
    doc = r.to_json()
    if args.parity and r.error is None and targets.get(cfg.target).has_firmware:
        # the reference sees the navigation the firmware sees: the same ODOMETRY times (--odometry-every)
        ref = run(scn, HilConfig(target=targets.REFERENCE, duration=args.duration, thruster_time_constant=args.thruster_tau,
                                 odometry_every=args.odometry_every, precision=args.precision))
        plain = host_sil.run(scn, "dlmpc", precision=args.precision, duration=args.duration,
                             thrusters=args.thruster_tau)
        doc["parity"] = parity(r, ref, plain.metrics["position_error"]["mean"])
    if args.json:
        try:
            write_output("--json", args.json, json.dumps(doc, indent=1, sort_keys=True, default=_jsonable) + "\n")
        except InputError as exc:
            print(f"hil_sim: {exc}", file=sys.stderr)
            return 2
    print(table_row(r))
    lk = r.link
    if lk:
        rt = lk["roundtrip_ms"]
        print(f"  {r.steps_done} steps, {lk['can']['raw_commands']} RawCommands, "
              f"{lk['can']['esc_status_tx']} esc.Status sent, ODOMETRY->RawCommand p50 {_ms(rt['p50'])} "
              f"p99 {_ms(rt['p99'])}; simulated {r.timing['simulated_s']:.1f} s in {r.timing['loop_s']:.2f} s")
    if "parity" in doc:
        p = doc["parity"]
        nan = float("nan")
        print(f"  parity ({args.precision}): mean error HIL {p.get('mean_error_hil', nan):.6f} m, "
              f"SIL --thrusters {p.get('mean_error_sil_thrusters', nan):.6f} m "
              f"(rel. diff {p.get('mean_error_rel_diff_sil_thrusters', nan):.2e}), "
              f"reference {p.get('mean_error_reference', nan):.6f} m (rel. diff {p.get('mean_error_rel_diff', nan):.2e})")
        if p["samples"]:
            print(f"  over {p['samples']} control steps: commands differ by at most {p['cmd_max_abs_diff_counts']} "
                  f"count(s) ({p['cmd_samples_differing']} steps differ), thrust by at most "
                  f"{p['thrust_max_abs_diff_steps']:.3f} and tau by at most {p['tau_max_abs_diff_steps']:.3f} "
                  f"quantization steps ({p['quantization_step_N']:.4f} N)")
    if args.plot:
        from .plots import plot_hil

        try:
            for path in plot_hil(r, args.plot):
                print(f"  wrote {path}")
        except OSError as exc:
            print(f"hil_sim: --plot {args.plot}: cannot write: {exc.strerror or exc}", file=sys.stderr)
            return 2
    if r.error is not None:
        print(f"hil_sim: run stopped after {r.steps_done} steps: {r.error}", file=sys.stderr)
        return 1
    return 0


def _ms(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3f} ms"


def _jsonable(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o)}")
