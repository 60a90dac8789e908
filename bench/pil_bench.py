#!/usr/bin/env python3
"""Processor-in-the-loop benchmark: the cost of each control step of the
Cortex-M4F firmware, measured by the firmware itself under QEMU.

Runs ``python -m hil_sim --target qemu`` on a scenario (default
paper-current, 200 s) with a telemetry log, takes every AUVMPC_MPC_STATUS
the firmware sent (one per control step, docs/pil.md), and reports
min / median / max of each part of the step (reference, outer loop, inner
loop, allocation, MAVLink I/O) and of their sum, in ticks of the firmware's
cost clock and in instructions. Under ``qemu-system-arm -icount shift=0``
every instruction advances the virtual clock by 1 ns, so
instructions = ticks * 1e9 / cost_clock_hz (40 per tick at 25 MHz).
Also records the footprint report of the ELF, the painted stack, the
parity of the mean error against the in-process float32 SIL run with the
thruster option, and the real-time factor. Writes JSON (out/bench/pil.json)
and prints a table with the ratio of the full step to the budget.

    pil_bench.py [--target qemu|stm32f405] [--scenario NAME] [--duration S] [--odometry-every N]
                 [--step-timeout S] [--out FILE] [--beside FILE ...]

--beside: JSON files of earlier runs (their --out) whose full-step median
and ratio to the budget are printed in one table with this run's (make
bench-pil: paper-current-nav beside bluerov2-station-fault).

--target: qemu (the mps2-an386 board, 25 MHz cost clock) or stm32f405
(the STM32F405 image under QEMU's netduinoplus2, 168 MHz cost clock:
1000/168 instructions per tick).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
FOOTPRINT = REPO / "build" / "mps2-an386" / "auvmpc-fw.footprint.json"
# Per PIL target: QEMU machine, footprint report of the image a board is flashed with, limits (port.mk).
BOARDS = {
    "qemu": ("mps2-an386", FOOTPRINT, (114688, 49152, 4096)),  # firmware/ports/mps2-an386/port.mk
    "stm32f405": ("netduinoplus2", REPO / "build" / "stm32f405" / "auvmpc-fw.footprint.json", (786432, 188416, 8192)),
}
PARTS = ("ref", "outer", "inner", "alloc", "io", "est")  # est: the state estimator in the step (0 when off)
#: Reported on its own line, not part of the step: the estimator over the control period (fusions after the commands).
EXTRA = ("est_period",)
BUDGET_INSTRUCTIONS = 250_000  # the budget of a full control step
ICOUNT_NS_PER_INSTRUCTION = 1  # -icount shift=0


def mpc_statuses(tlog: str | os.PathLike) -> dict[int, Any]:
    """Every AUVMPC_MPC_STATUS in a hil_sim telemetry log, by step number (the last one of each step)."""
    sys.path.insert(0, str(REPO / "host"))
    from auvmpc.monitor import load_dialect
    from pymavlink import mavutil

    load_dialect()
    log = mavutil.mavlink_connection(str(tlog), dialect="auvmpc", robust_parsing=True)
    out: dict[int, Any] = {}
    try:
        while True:
            m = log.recv_match(type="AUVMPC_MPC_STATUS")
            if m is None:
                break
            out[int(m.step)] = m
    finally:
        log.close()
    return out


def step_costs(statuses: dict[int, Any]) -> list[dict[str, int]]:
    """Per control step that ran the controller: ticks of each part, the clock, the painted stack."""
    rows = []
    for step in sorted(statuses):
        m = statuses[step]
        if getattr(m, "cost_clock_hz", 0) == 0 or m.outer_ticks == 0:
            continue  # an old dialect, or a step that did not run the loops (disarmed)
        row = {p: int(getattr(m, f"{p}_ticks", 0)) for p in (*PARTS, *EXTRA)}
        row.update(step=step, clock_hz=int(m.cost_clock_hz), stack_used=int(m.stack_used),
                   tracking_error=float(m.tracking_error))
        rows.append(row)
    return rows


def summarize(rows: list[dict[str, int]]) -> dict[str, Any]:
    """min / median / max per part and of the full step, in ticks and instructions."""
    if not rows:
        raise ValueError("no control step with cost fields in the log")
    hz = rows[0]["clock_hz"]
    per_tick = 1e9 / hz / ICOUNT_NS_PER_INSTRUCTION
    out: dict[str, Any] = {"steps": len(rows), "cost_clock_hz": hz, "instructions_per_tick": per_tick}
    for name in (*PARTS, "total", *EXTRA):
        vals = [sum(r[p] for p in PARTS) if name == "total" else r[name] for r in rows]
        out[name] = {
            "ticks": {"min": min(vals), "median": statistics.median(vals), "max": max(vals)},
            "instructions": {"min": round(min(vals) * per_tick), "median": round(statistics.median(vals) * per_tick),
                             "max": round(max(vals) * per_tick)},
        }
    out["stack_painted_max_bytes"] = max(r["stack_used"] for r in rows)
    return out


def run_pil(scenario: str, duration: float | None, every: int, workdir: str,
            parity: bool = True, extra: list[str] | None = None,
            target: str = "qemu", step_timeout: float | None = None) -> tuple[dict, str, subprocess.CompletedProcess]:
    """hil_sim through QEMU with a tlog; returns (its JSON, the tlog path, the process)."""
    js = os.path.join(workdir, "pil.json")
    tlog = os.path.join(workdir, "pil.tlog")
    cmd = [sys.executable, "-m", "hil_sim", "--target", target, "--scenario", scenario,
           "--odometry-every", str(every), "--json", js, "--tlog", tlog]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    if parity:
        cmd.append("--parity")
    if step_timeout is not None:
        cmd += ["--step-timeout", str(step_timeout)]
    cmd += extra or []
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, check=False)
    doc = json.loads(Path(js).read_text()) if os.path.exists(js) else {}
    return doc, tlog, proc


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--target", choices=sorted(BOARDS), default="qemu")
    ap.add_argument("--scenario", default="paper-current-nav")  # with navigation noise: the estimator on
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    ap.add_argument("--odometry-every", type=int, default=10,
                    help="ODOMETRY every N plant steps (default 10: once per control step)")
    ap.add_argument("--step-timeout", type=float, default=10.0,
                    help="s to wait for each RawCommand (hil_sim's; generous: QEMU on a loaded machine)")
    ap.add_argument("--out", default=str(REPO / "out" / "bench" / "pil.json"))
    ap.add_argument("--beside", nargs="*", default=[], metavar="FILE",
                    help="JSON of earlier runs to print in one table with this one's full step")
    args = ap.parse_args()
    earlier = []
    for f in args.beside:
        try:
            earlier.append(json.loads(Path(f).read_text(encoding="utf-8")))
        except (OSError, ValueError) as e:
            print(f"pil_bench: --beside {f}: {e} (expected the JSON a pil_bench.py run wrote)", file=sys.stderr)
            return 2

    with tempfile.TemporaryDirectory(prefix="pil_bench-") as wd:
        doc, tlog, proc = run_pil(args.scenario, args.duration, args.odometry_every, wd, target=args.target,
                                  step_timeout=args.step_timeout)
        print(proc.stdout, end="")
        if proc.returncode != 0 or doc.get("error"):
            print(f"pil_bench: the PIL run failed (status {proc.returncode}): {doc.get('error')}\n{proc.stderr}",
                  file=sys.stderr)
            return 1
        summary = summarize(step_costs(mpc_statuses(tlog)))
    machine, fp_path, limits = BOARDS[args.target]
    footprint = json.loads(fp_path.read_text()) if fp_path.is_file() else {}
    par = doc.get("parity", {})
    result = {
        "scenario": args.scenario,
        "simulated_s": doc["timing"]["simulated_s"],
        "odometry_every": args.odometry_every,
        "target": args.target,
        "qemu": f"qemu-system-arm -M {machine} -icount shift=0",
        "cost": summary,
        "budget_instructions": BUDGET_INSTRUCTIONS,
        "full_step_median_over_budget": summary["total"]["instructions"]["median"] / BUDGET_INSTRUCTIONS,
        "footprint": {k: footprint.get(k) for k in ("flash_bytes", "static_ram_bytes", "ram_with_stack_bytes",
                                                    "stack_worst_bytes", "stack_reserved_bytes")},
        "stack_painted_max_bytes": summary["stack_painted_max_bytes"],
        "real_time_factor": doc["timing"]["real_time_factor"],
        "position_error": doc["metrics"]["position_error"] if doc.get("metrics") else None,
        "parity": {k: par.get(k) for k in ("mean_error_hil", "mean_error_sil_thrusters",
                                           "mean_error_rel_diff_sil_thrusters", "mean_error_reference",
                                           "mean_error_rel_diff", "cmd_max_abs_diff_counts",
                                           "cmd_samples_differing", "samples")},
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")

    hz = summary["cost_clock_hz"]
    print(f"\nPIL cost per control step on {args.target} ({summary['steps']} steps of {args.scenario}, "
          f"firmware clock {hz / 1e6:g} MHz, {summary['instructions_per_tick']:g} instructions per tick)")
    print("| part (instructions) | min | median | max |\n|---|---|---|---|")
    for name in (*PARTS, "total", *EXTRA):
        i = summary[name]["instructions"]
        label = "est_period (own line: the estimator over the period, after the commands)" if name in EXTRA else name
        print(f"| {label} | {i['min']:,} | {i['median']:,} | {i['max']:,} |")
    print(f"full step median / budget {BUDGET_INSTRUCTIONS:,}: {result['full_step_median_over_budget']:.2f}x")
    fp = result["footprint"]
    if fp.get("flash_bytes") is not None:
        print(f"footprint: flash {fp['flash_bytes']} B / {limits[0]}, static RAM {fp['static_ram_bytes']} B / {limits[1]}, "
              f"stack bound {fp['stack_worst_bytes']} B / {limits[2]}, painted {result['stack_painted_max_bytes']} B")
    if par.get("mean_error_hil") is not None:
        rel = par.get("mean_error_rel_diff_sil_thrusters")
        print(f"parity: mean error PIL {par['mean_error_hil']:.6f} m vs the float32 reference given the same "
              f"ODOMETRY stream {par.get('mean_error_reference', float('nan')):.6f} m (ratio of difference "
              f"{par.get('mean_error_rel_diff', float('nan')):.2e}); commands differ by at most "
              f"{par.get('cmd_max_abs_diff_counts')} counts at {par.get('cmd_samples_differing')} of "
              f"{par.get('samples')} steps")
        print(f"        float32 SIL+thrusters fusing every solution {par.get('mean_error_sil_thrusters', float('nan')):.6f} m "
              f"(ratio of difference {rel:.2e}; with --odometry-every > 1 the firmware sees fewer solutions)")
    print(f"real-time factor x{result['real_time_factor']:.1f}; wrote {out}")
    if earlier:
        print(side_by_side([*earlier, result]))
    return 0


def side_by_side(runs: list[dict]) -> str:
    """The full step of several runs (pil_bench JSON documents) in one table, with the ratio to the budget."""
    lines = [f"\nFull control step against the budget of {BUDGET_INSTRUCTIONS:,} instructions",
             "| scenario | target | steps | min | median | max | median / budget |", "|---|---|---|---|---|---|---|"]
    for r in runs:
        i = r["cost"]["total"]["instructions"]
        lines.append(f"| {Path(r['scenario']).stem} | {r['target']} | {r['cost']['steps']} | {i['min']:,} | "
                     f"{i['median']:,} | {i['max']:,} | {i['median'] / BUDGET_INSTRUCTIONS:.3f}x |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
