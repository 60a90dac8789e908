"""Command line: ``python -m auvmpc sil|table|monitor ...``.

User mistakes (unknown names, bad scenario files, numbers outside the limits
of docs/scenarios.md, an output that cannot be written) print one clear line
to stderr and exit with status 2; there is no traceback for them. A run within
every limit whose closed loop diverges prints one line and exits with 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .controllers import CONTROLLERS, ConfigError
from .inputcheck import (
    InputError,
    check_option,
    check_output_dir,
    check_output_file,
    check_scenario,
    probe_output_file,
    write_output,
)
from .metrics import PAPER_TABLES
from .scenarios import ScenarioError, builtin_names

PAPER_SCENARIOS = ("paper-none", "paper-current", "paper-random")
TABLE_NUMBERS = {"paper-none": 2, "paper-current": 3, "paper-random": 4}


class UsageError(Exception):
    """A user mistake: reported without a traceback."""


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def _nonnegative_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds >= 0, got {text!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a number of seconds >= 0, got {text!r}")
    return v


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def _yes_no(text: str) -> bool:
    if text.lower() in ("yes", "true", "1"):
        return True
    if text.lower() in ("no", "false", "0"):
        return False
    raise argparse.ArgumentTypeError(f"expected yes or no, got {text!r}")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m auvmpc", description="AUV double-loop MPC: SIL simulator")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("sil", help="run one scenario with one controller")
    s.add_argument(
        "--scenario", required=True, help=f"built-in name ({', '.join(builtin_names())}) or a .toml file"
    )
    s.add_argument("--controller", required=True, choices=CONTROLLERS)
    s.add_argument("--seed", type=_seed, default=None, help="random seed (default: the scenario's)")
    s.add_argument("--duration", type=_positive_float, default=None, help="seconds (default: the scenario's)")
    s.add_argument(
        "--json", metavar="OUT", help="write the run's metrics as JSON (timing goes to OUT.timing.json)"
    )
    s.add_argument("--plot", metavar="DIR", help="write the figures as PNG into DIR")
    s.add_argument("--precision", choices=("double", "float"), default="double")
    s.add_argument(
        "--mode",
        choices=("paper", "ltv"),
        default=None,
        help="prediction mode of the MPC loops (default: the configured one, ltv)",
    )
    s.add_argument(
        "--current-told",
        type=_yes_no,
        default=None,
        metavar="yes|no",
        help="whether the controller is told the current (default: the scenario's)",
    )
    s.add_argument(
        "--estimate",
        type=_yes_no,
        default=None,
        metavar="yes|no",
        help="give the controller the state estimator's estimate instead of the navigation (default: yes "
        "for dlmpc with a [navigation] table, no otherwise; docs/estimator.md)",
    )
    s.add_argument(
        "--increment-bound",
        type=_yes_no,
        default=False,
        metavar="yes|no",
        help="give a baseline (mpc, tsmc) the designed MPC's bound on the tau increment per sample, "
        "so that all three drive the same actuator (default: no, as in the paper; docs/baselines.md)",
    )
    s.add_argument(
        "--thrusters",
        type=_nonnegative_float,
        nargs="?",
        const=0.1,
        default=None,
        metavar="T",
        help="thruster option: the firmware's allocation, curve and quantization, then rotors with a "
        "first-order lag of T s (default 0.1), between controller and plant (as hil_sim)",
    )
    t = sub.add_parser("table", help="the paper's Tables 2-4: 3 scenarios x 3 controllers, both modes")
    t.add_argument(
        "--out", metavar="DIR", default=None, help="write results.json, timing.json and figures here"
    )
    t.add_argument("--precision", choices=("double", "float"), default="double")
    t.add_argument("--seed", type=_seed, default=None)
    t.add_argument("--duration", type=_positive_float, default=None)
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    sub.add_parser("monitor", help="telemetry monitor (auvmpc.monitor)", add_help=False)
    from .campaign_cli import add_parser as _add_campaign

    _add_campaign(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "monitor":
        return _monitor(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        if args.command == "sil":
            return cmd_sil(args)
        if args.command == "campaign":
            from .campaign_cli import cmd_campaign

            return cmd_campaign(args)
        return cmd_table(args)
    except (UsageError, ScenarioError, ConfigError, InputError) as exc:  # campaign.SpecError is a ValueError: below
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        from .campaign import SpecError

        if not isinstance(exc, SpecError):
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2


def _monitor(argv: list[str]) -> int:
    try:
        from . import monitor
    except ImportError as exc:
        print(f"error: the telemetry monitor (auvmpc.monitor) is not available: {exc}", file=sys.stderr)
        return 2
    rc = monitor.main(argv)
    return 0 if rc is None else int(rc)


def _load(name: str):
    from . import scenarios

    return scenarios.load(name)


def cmd_sil(args) -> int:
    from . import sil

    scn = _load(args.scenario)
    # Everything checked before anything is allocated (auvmpc.inputcheck).
    check_scenario(scn, args.duration)
    check_option("--thrusters", "thruster_tau", args.thrusters)
    check_output_file("--json", args.json)
    probe_output_file("--json", args.json)
    check_output_dir("--plot", args.plot)
    from .campaign_cli import terminal_progress

    try:
        with terminal_progress(f"{scn.name} / {args.controller}") as progress:
            r = sil.run(
                scn,
                args.controller,
                precision=args.precision,
                seed=args.seed,
                duration=args.duration,
                mode=args.mode,
                told=args.current_told,
                thrusters=args.thrusters,
                progress=progress,
                estimate=args.estimate,
                increment_bound=args.increment_bound,
            )
    except (ValueError, FloatingPointError, OverflowError) as exc:
        if isinstance(exc, ScenarioError) or not _diverged(exc):
            raise
        print(f"error: {scn.name} / {args.controller}: the run diverged (the scenario is within its limits, "
              f"the closed loop is not stable): {exc}", file=sys.stderr)
        return 1
    pe = r.metrics["position_error"]
    print(
        f"{scn.name} / {r.controller} (mode {r.config['mode'] or '-'}, {args.precision}, seed {r.config['seed']}, "
        f"current {'told' if r.config['current_told'] else 'not told'}, {r.config['duration']:g} s"
        + (f", thrusters T = {args.thrusters:g} s" if args.thrusters is not None else "") + ")"
    )
    print(
        f"  position error after {scn.metric_start:g} s: max {pe['max']:.4f}  min {pe['min']:.4f}  "
        f"mean {pe['mean']:.4f}  rms {pe['rms']:.4f} m"
    )
    print(f"  hard-constraint violations: {r.metrics['hard_constraint_violations']['total']}")
    for loop, q in r.metrics["qp"].items():
        print(
            f"  {loop} QP: {q['status']}, iterations mean {q['iterations_mean']:.2f} max {q['iterations_max']}, "
            f"held {q['held']}"
        )
    tm = r.timing
    print(
        f"  controller step: p50 {tm['step_ms_p50']:.3f} ms, p99 {tm['step_ms_p99']:.3f} ms; "
        f"wall {tm['wall_s']:.2f} s"
    )
    if args.json:
        out = Path(args.json)
        _write_json(out, r.to_json(), "--json")
        _write_json(out.with_suffix(".timing.json"), r.timing, "--json")
        print(f"  wrote {out}")
    if args.plot:
        from .plots import plot_runs

        try:
            for p in plot_runs([r], args.plot, prefix=f"{scn.name}-{r.controller}"):
                print(f"  wrote {p}")
        except OSError as exc:
            raise InputError(f"--plot {args.plot}: cannot write: {exc.strerror or exc}") from None
    return 0


def _diverged(exc: BaseException) -> bool:
    """A run that blew up (non-finite state), as opposed to a bug."""
    text = str(exc).lower()
    return isinstance(exc, (FloatingPointError, OverflowError)) or "nan" in text or "finite" in text or "inf" in text


def _write_json(path: Path, obj: Any, option: str = "--out") -> None:
    write_output(option, path, json.dumps(obj, indent=1, sort_keys=True) + "\n")


def table_runs(scn_name: str) -> list[dict[str, Any]]:
    """The runs of one paper table: the designed MPC in both modes (and not told
    the current where there is one), then both baselines."""
    runs = [
        {
            "label": "designed MPC, paper mode",
            "controller": "dlmpc",
            "mode": "paper",
            "told": False,
            "paper": "dlmpc",
        },
        {
            "label": "designed MPC, ltv mode",
            "controller": "dlmpc",
            "mode": "ltv",
            "told": None,
            "paper": None,
        },
    ]
    if scn_name != "paper-none":
        runs.append(
            {
                "label": "designed MPC, ltv, not told",
                "controller": "dlmpc",
                "mode": "ltv",
                "told": False,
                "paper": None,
            }
        )
    runs += [
        {
            "label": "conventional MPC, paper mode",
            "controller": "mpc",
            "mode": "paper",
            "told": None,
            "paper": "mpc",
        },
        {
            "label": "conventional MPC, ltv mode",
            "controller": "mpc",
            "mode": "ltv",
            "told": None,
            "paper": None,
        },
        {"label": "TSMC", "controller": "tsmc", "mode": None, "told": None, "paper": "tsmc"},
    ]
    if scn_name != "paper-none":
        # the baselines driving the designed MPC's actuator: its hard bound on the tau increment
        # per sample (docs/baselines.md), so that the comparison is between control laws
        runs += [
            {
                "label": BOUNDED_MPC,
                "controller": "mpc",
                "mode": "ltv",
                "told": None,
                "paper": None,
                "increment_bound": True,
            },
            {
                "label": BOUNDED_TSMC,
                "controller": "tsmc",
                "mode": None,
                "told": None,
                "paper": None,
                "increment_bound": True,
            },
        ]
    return runs


BOUNDED_MPC = "conventional MPC, ltv, increment bound"
BOUNDED_TSMC = "TSMC, increment bound"


def _progress(i: int, n: int, what: str, enabled: bool) -> None:
    if not enabled:
        return
    width = 30
    done = int(width * i / n)
    sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n} {what:<44.44}")
    if i == n:
        sys.stderr.write("\n")
    sys.stderr.flush()



def _mark(t: dict) -> str:
    """[ok] / [MISSED] for a target; [no] for a comparison that is not one."""
    if t["met"]:
        return "ok"
    return "MISSED" if t.get("target", True) else "no (comparison only)"


def _word(t: dict) -> str:
    if t["met"]:
        return "met"
    return "**missed**" if t.get("target", True) else "not met (a comparison, not a target)"


def cmd_table(args) -> int:
    from . import sil

    plan = [(s, spec) for s in PAPER_SCENARIOS for spec in table_runs(s)]
    show = not args.no_progress
    results: dict[str, list] = {s: [] for s in PAPER_SCENARIOS}
    scns = {s: _load(s) for s in PAPER_SCENARIOS}
    for s in PAPER_SCENARIOS:
        check_scenario(scns[s], args.duration)
    check_output_dir("--out", args.out)
    t0 = time.perf_counter()
    for i, (s, spec) in enumerate(plan):
        _progress(i, len(plan), f"{s} {spec['label']}", show)
        r = sil.run(
            scns[s],
            spec["controller"],
            precision=args.precision,
            seed=args.seed,
            duration=args.duration,
            mode=spec["mode"],
            told=spec["told"],
            increment_bound=spec.get("increment_bound", False),
        )
        results[s].append((spec, r))
    _progress(len(plan), len(plan), "done", show)
    wall = time.perf_counter() - t0
    print(format_tables(results))
    targets = check_targets(results)
    print("\nTargets:")
    for t in targets:
        print(f"  [{_mark(t)}] {t['what']}: {t['detail']}")
    n_paper9 = sum(1 for s in PAPER_SCENARIOS for spec, _ in results[s] if spec["paper"] is not None)
    runs_wall = sum(r.timing["wall_s"] for s in PAPER_SCENARIOS for _, r in results[s])
    print(
        f"\n{len(plan)} runs in {wall:.1f} s wall ({runs_wall:.1f} s in the simulation loops; "
        f"the paper's {n_paper9} runs: "
        f"{sum(r.timing['wall_s'] for s in PAPER_SCENARIOS for spec, r in results[s] if spec['paper']):.1f} s)"
    )
    if args.out:
        out = Path(args.out)
        doc = {
            "paper": {
                s: {c: dict(zip(("max", "min", "mean"), v)) for c, v in PAPER_TABLES[s].items()}
                for s in PAPER_SCENARIOS
            },
            "runs": [
                dict(label=spec["label"], **r.to_json()) for s in PAPER_SCENARIOS for spec, r in results[s]
            ],
            "targets": targets,
        }
        _write_json(out / "results.json", doc)
        _write_json(
            out / "timing.json",
            {
                "total_wall_s": wall,
                "runs": [
                    {"scenario": s, "label": spec["label"], **r.timing}
                    for s in PAPER_SCENARIOS
                    for spec, r in results[s]
                ],
            },
        )
        write_output("--out", out / "tables.md", format_markdown(results, targets))
        from .plots import plot_runs

        for s in PAPER_SCENARIOS:
            # the figures overlay the paper's runs and ours; the bounded baselines are in the tables
            plot_runs([r for spec, r in results[s] if not spec.get("increment_bound")], out, prefix=s)
        print(
            f"wrote {out / 'results.json'}, {out / 'tables.md'}, {out / 'timing.json'} and figures in {out}/"
        )
    return 0


def format_tables(results) -> str:
    lines = []
    for s in PAPER_SCENARIOS:
        lines.append(f"\nTable {TABLE_NUMBERS[s]} ({s}): position error after 20 s, m")
        lines.append(
            f"  {'method':<38} {'ours max':>9} {'min':>8} {'mean':>8}   {'paper max':>9} {'min':>8} "
            f"{'mean':>8}  {'mean ratio':>10}"
        )
        for spec, r in results[s]:
            pe = r.metrics["position_error"]
            row = f"  {spec['label']:<38} {pe['max']:9.4f} {pe['min']:8.4f} {pe['mean']:8.4f}"
            paper = PAPER_TABLES[s].get(spec["paper"]) if spec["paper"] else None
            if spec["paper"] is None:
                paper = PAPER_TABLES[s][spec["controller"]]
                row += f"   {'':>27}  {pe['mean'] / paper[2]:10.3f}"
            elif paper:
                row += f"   {paper[0]:9.4f} {paper[1]:8.4f} {paper[2]:8.4f}  {pe['mean'] / paper[2]:10.3f}"
            lines.append(row)
    return "\n".join(lines)


def format_markdown(results, targets) -> str:
    """The tables and targets as Markdown (for docs/results.md)."""
    lines = []
    for s in PAPER_SCENARIOS:
        lines += [
            f"### Table {TABLE_NUMBERS[s]}: {s}",
            "",
            "| method | max | min | mean | paper max | paper min | paper mean | mean / paper |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for spec, r in results[s]:
            pe = r.metrics["position_error"]
            paper = PAPER_TABLES[s][spec["paper"] or spec["controller"]]
            shown = paper if spec["paper"] else ("", "", "")
            cells = [f"{x:.4f}" if x != "" else "" for x in shown]
            lines.append(
                f"| {spec['label']} | {pe['max']:.4f} | {pe['min']:.4f} | {pe['mean']:.4f} | "
                f"{' | '.join(cells)} | {pe['mean'] / paper[2]:.3f} |"
            )
        lines.append("")
    lines += ["### Targets", ""]
    lines += [f"- {_word(t)}: {t['what']} ({t['detail']})" for t in targets]
    return "\n".join(lines) + "\n"


def check_targets(results) -> list[dict[str, Any]]:
    """The issue's targets, each with whether it is met and the numbers."""
    out = []

    def get(s, label):
        for spec, r in results[s]:
            if spec["label"] == label:
                return r.metrics["position_error"]["mean"]
        return None

    paper_mean = {s: PAPER_TABLES[s]["dlmpc"][2] for s in PAPER_SCENARIOS}
    ratios = {s: get(s, "designed MPC, paper mode") / paper_mean[s] for s in PAPER_SCENARIOS}
    out.append(
        {
            "what": "paper mode (not told the current, as in the paper): mean error within 2x of the "
            "paper's (ratio in [0.5, 2])",
            "met": all(0.5 <= v <= 2.0 for v in ratios.values()),
            "detail": ", ".join(f"{s} {v:.2f}" for s, v in ratios.items()),
        }
    )
    ltv = {s: get(s, "designed MPC, ltv mode") / paper_mean[s] for s in PAPER_SCENARIOS}
    out.append(
        {
            "what": "ltv mode: mean error at most a tenth of the paper's",
            "met": all(v <= 0.1 for v in ltv.values()),
            "detail": ", ".join(f"{s} {v:.3f}" for s, v in ltv.items()),
        }
    )
    nt = {s: get(s, "designed MPC, ltv, not told") / paper_mean[s] for s in PAPER_SCENARIOS[1:]}
    out.append(
        {
            "what": "ltv mode, not told the current: at or below the paper's mean error",
            "met": all(v <= 1.0 for v in nt.values()),
            "detail": ", ".join(f"{s} {v:.3f}" for s, v in nt.items()),
        }
    )
    for s in PAPER_SCENARIOS[1:]:
        for mine, mpc in (
            ("designed MPC, paper mode", "conventional MPC, paper mode"),
            ("designed MPC, ltv mode", "conventional MPC, ltv mode"),
            ("designed MPC, ltv, not told", "conventional MPC, ltv mode"),
        ):
            ours = get(s, mine)
            base = {lbl: get(s, lbl) for lbl in (mpc, "TSMC")}
            out.append(
                {
                    "what": f"{s}: {mine} beats both baselines on mean error",
                    "met": all(ours < v for v in base.values()),
                    # the target is the designed MPC as configured (ltv,
                    # told); the other rows are compared for information
                    "target": mine == "designed MPC, ltv mode",
                    "detail": f"ours {ours:.4f} m, " + ", ".join(f"{k} {v:.4f} m" for k, v in base.items()),
                }
            )
    for s in PAPER_SCENARIOS[1:]:
        ours = get(s, "designed MPC, ltv, not told")
        base = {lbl: get(s, lbl) for lbl in (BOUNDED_MPC, BOUNDED_TSMC)}
        if None in base.values():
            continue
        out.append(
            {
                "what": f"{s}: designed MPC, ltv, not told beats both baselines given its increment bound",
                "met": all(ours < v for v in base.values()),
                "target": False,
                "detail": f"ours {ours:.4f} m, " + ", ".join(f"{k} {v:.4f} m" for k, v in base.items()),
            }
        )
    # the state-estimator work's noise-free line: not told the random current, at or below TSMC's
    ours, tsmc, tsmc_b = (get("paper-random", lbl) for lbl in ("designed MPC, ltv, not told", "TSMC", BOUNDED_TSMC))
    out.append(
        {
            "what": "paper-random, not told: designed MPC at or below TSMC's mean error (TSMC without an "
            "increment bound, as in the paper)",
            "met": ours <= tsmc,
            "detail": f"ours {ours:.4f} m, TSMC {tsmc:.4f} m",
        }
    )
    if tsmc_b is not None:
        out.append(
            {
                "what": "paper-random, not told: designed MPC at or below TSMC's mean error, TSMC given the "
                "same increment bound",
                "met": ours <= tsmc_b,
                "detail": f"ours {ours:.4f} m, TSMC {tsmc_b:.4f} m",
            }
        )
    viol = sum(
        r.metrics["hard_constraint_violations"]["total"] for s in PAPER_SCENARIOS for _, r in results[s]
    )
    out.append(
        {"what": "no hard-constraint violation in any run", "met": viol == 0, "detail": f"{viol} violations"}
    )
    return out
