"""QP benchmark: the firmware's solver against daqp, quadprog and OSQP on one corpus.

Corpus:
* ``random``: QPs with a known optimum (bench/qpgen.py), 5..40 variables, up to
  200 rows, condition numbers up to 1e6.
* ``outer`` / ``inner``: the QPs of both MPC loops recorded along the paper's
  spiral in closed loop (paper-none, paper-current, paper-random scenarios),
  built with ``auvmpc_outer_build_qp`` / ``auvmpc_inner_build_qp`` on the
  controller's state before each step.

Timings, all in this one process and on the same QPs: every solver is called
REPEATS times per QP and the fastest call counts (the machine is shared);
the table reports the mean over a corpus of that per-QP time. This solver is
timed through the cffi call on a prepared problem struct (call overhead
included, about a microsecond), the others through their Python entry points
on prepared arrays (their wrappers included). The C harness
(bench/qp_harness.c, -O2) times the same solver without Python. Results go to
out/bench/qp.json and a table on stdout. Ratios are measured, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import qpgen
from auvmpc import native

QP_INF = qpgen.QP_INF


# ----------------------------------------------------------------- recording

def record_closed_loop(scenarios: list[str], duration: float | None) -> list[dict]:
    """Run dlmpc along the spiral and record, before each step, both loops' QPs.

    The controller struct is copied before the step; the outer QP is built from
    the copy, the inner QP from the copy with the step's velocity command and
    the outer loop's plan, so both are exactly the QPs that step solved (the
    inner one is checked against the controller's own QP buffer).
    """
    from auvmpc import scenarios as scn_mod
    from auvmpc import sil

    records: list[dict] = []
    original_make = sil.make_controller

    def make_recording(name, config, vehicle, precision="double", **kw):
        ctl = original_make(name, config, vehicle, precision, **kw)
        nat = ctl.ctl
        ffi, lib = nat.ffi, nat.lib
        orig_step = nat.step
        scratch = ffi.new("auvmpc_controller_t *")
        prob = ffi.new("auvmpc_qp_problem_t *")

        def step(eta, nu, eta_ref, current_ned=None):
            inp = nat.fill_input(eta, nu, eta_ref, current_ned)
            scratch[0] = nat.cdata[0]
            if lib.auvmpc_outer_build_qp(scratch, inp, prob) == 0:
                rec = _problem_from_c(ffi, prob)
                rec["warm"] = [int(scratch.warm_outer[i]) for i in range(scratch.n_warm_outer)]
                rec["kind"] = "outer"
                records.append(rec)
            res = orig_step(eta, nu, eta_ref, current_ned)
            nu_cmd = ffi.new("auvmpc_real_t[]", [float(v) for v in res.nu_cmd])
            inp = nat.fill_input(eta, nu, eta_ref, current_ned)
            if lib.auvmpc_inner_build_qp(scratch, inp, nu_cmd, nat.cdata.scratch.nu_plan, prob) == 0:
                rec = _problem_from_c(ffi, prob)
                rec["warm"] = [int(scratch.warm_inner[i]) for i in range(scratch.n_warm_inner)]
                rec["kind"] = "inner"
                mine = _problem_from_c(ffi, nat.cdata.qp_prob)
                rec["matches_controller"] = bool(
                    mine["H"].shape == rec["H"].shape and np.array_equal(mine["H"], rec["H"])
                    and np.array_equal(mine["f"], rec["f"]))
                records.append(rec)
            return res

        nat.step = step
        return ctl

    sil.make_controller = make_recording
    try:
        for name in scenarios:
            scn = scn_mod.load(name)
            start = len(records)
            sil.run(scn, "dlmpc", duration=duration)
            for rec in records[start:]:
                rec["scenario"] = name
    finally:
        sil.make_controller = original_make
    return records


def _problem_from_c(ffi, prob) -> dict:
    n, m = int(prob.n), int(prob.m)
    real = np.float32 if ffi.sizeof("auvmpc_real_t") == 4 else np.float64

    def arr(field, count):
        return np.frombuffer(ffi.buffer(field), dtype=real, count=count).astype(np.float64)

    lb = arr(prob.lb, n)
    ub = arr(prob.ub, n)
    return {"H": arr(prob.H, n * n).reshape(n, n), "f": arr(prob.f, n),
            "A": arr(prob.A, m * n).reshape(m, n), "b": arr(prob.b, m),
            "lb": np.where(lb <= -QP_INF, -np.inf, lb), "ub": np.where(ub >= QP_INF, np.inf, ub)}


# ------------------------------------------------------------------- timing

def _best_time(repeats: int, fn, *args) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(*args)
        dt = time.perf_counter() - t0
        best = min(best, dt)
    return best


class OurSolver:
    """auvmpc_qp_solve on a prepared problem struct (one precision)."""

    def __init__(self, precision: str):
        self.ffi, self.lib = native.load(precision)
        self.real = np.float32 if precision == "float" else np.float64
        self.work = self.ffi.new("auvmpc_qp_workspace_t *")
        self.info = self.ffi.new("auvmpc_qp_info_t *")
        self.x = self.ffi.new("auvmpc_real_t[]", 64)

    def prepare(self, p: dict, warm: list[int] | None = None):
        ffi = self.ffi
        prob = ffi.new("auvmpc_qp_problem_t *")
        n, m = p["H"].shape[0], p["A"].shape[0]
        prob.n, prob.m = n, m
        for field, values in (("H", p["H"].ravel()), ("f", p["f"]), ("lb", np.maximum(p["lb"], -QP_INF)),
                              ("ub", np.minimum(p["ub"], QP_INF)), ("A", p["A"].ravel()), ("b", p["b"])):
            if values.size:
                view = np.frombuffer(ffi.buffer(getattr(prob, field)), dtype=self.real)
                view[: values.size] = values
        warm = warm or []
        warm_c = ffi.new("int16_t[]", max(1, len(warm)))
        for i, k in enumerate(warm):
            warm_c[i] = k
        return prob, warm_c, len(warm)

    def call(self, prepared):
        """The bare C call (what is timed)."""
        prob, warm_c, n_warm = prepared
        return self.lib.auvmpc_qp_solve(prob, self.ffi.NULL, warm_c if n_warm else self.ffi.NULL, n_warm,
                                        self.work, self.x, self.info)

    def solve(self, prepared):
        prob = prepared[0]
        err = self.call(prepared)
        if err != 0:
            raise RuntimeError(f"auvmpc_qp_solve: {err}")
        n = prob.n
        x = np.frombuffer(self.ffi.buffer(self.x), dtype=self.real, count=n).astype(np.float64)
        return x, int(self.info.status), int(self.info.iterations)


def _daqp_model(form):
    import daqp

    h, f, a, bu, bl = form
    if a.shape[0] == 0:
        # daqp 0.11's Model.update indexes A out of bounds when it has no rows:
        # give it one all-zero row with infinite bounds, which never binds.
        a = np.zeros((1, h.shape[0]))
        bu = np.append(bu, QP_INF)
        bl = np.append(bl, -QP_INF)
    model = daqp.Model()
    model.setup(h.copy(), f.copy(), a.copy(), bu.copy(), bl.copy())

    def run():
        # What an MPC does every step: new data into the allocated workspace, solve.
        model.update(H=h, f=f, A=a, bupper=bu, blower=bl)
        return model.solve()

    return run


def call_overhead(repeats: int = 2000) -> dict:
    """Time of each entry point on a trivial QP (n = 2, one row): the wrapper's share of every call."""
    p = {"H": np.eye(2), "f": np.array([-1.0, 0.0]), "A": np.array([[1.0, 1.0]]), "b": np.array([0.5]),
         "lb": np.full(2, -1.0), "ub": np.full(2, 1.0)}
    ours = OurSolver("double")
    prep = ours.prepare(p)
    form_d, form_q = qpgen.daqp_form(p), qpgen.quadprog_form(p)
    model = _daqp_model(form_d)
    fns = {"ours": lambda: ours.call(prep), "daqp": lambda: qpgen.solve_daqp(p, form_d),
           "daqp_model": model, "quadprog": lambda: qpgen.solve_quadprog(p, form_q)}
    # Fastest single call, as for the corpora.
    return {name: _best_time(repeats, fn) for name, fn in fns.items()}


def time_solvers(problems: list[dict], repeats: int, osqp_every: int) -> dict:
    """Per-QP best time (s) and solution of every solver; accuracy against x* when known.

    OSQP (setup + solve, a new QP each call) runs on every osqp_every-th QP only
    (0: none), once each: it is two to three orders of magnitude slower here.
    """
    import daqp  # noqa: F401  (fail early if missing)
    import quadprog  # noqa: F401

    ours_d, ours_f = OurSolver("double"), OurSolver("float")
    keys = ("ours", "ours_warm", "ours_float", "daqp", "daqp_model", "quadprog", "osqp", "ours_on_osqp_subset")
    out: dict[str, list] = {k: [] for k in keys}
    iters, iters_warm, status, dev_float, err_ours, err_daqp, err_osqp = [], [], [], [], [], [], []
    for k, p in enumerate(problems):
        prep = ours_d.prepare(p)
        x, st, it = ours_d.solve(prep)
        out["ours"].append(_best_time(repeats, ours_d.call, prep))
        status.append(st)
        iters.append(it)
        if p.get("warm") is not None:
            prep_w = ours_d.prepare(p, p["warm"])
            _xw, _stw, itw = ours_d.solve(prep_w)
            iters_warm.append(itw)
            out["ours_warm"].append(_best_time(repeats, ours_d.call, prep_w))
        prep_f = ours_f.prepare(p)
        xf, _stf, _itf = ours_f.solve(prep_f)
        out["ours_float"].append(_best_time(repeats, ours_f.call, prep_f))
        dev_float.append(float(np.max(np.abs(xf - x) / (1.0 + np.abs(x)))))

        form_d = qpgen.daqp_form(p)
        xd, flag = qpgen.solve_daqp(p, form_d)
        out["daqp"].append(_best_time(repeats, qpgen.solve_daqp, p, form_d))
        out["daqp_model"].append(_best_time(repeats, _daqp_model(form_d)))
        form_q = qpgen.quadprog_form(p)
        xq = qpgen.solve_quadprog(p, form_q)
        out["quadprog"].append(_best_time(repeats, qpgen.solve_quadprog, p, form_q))
        ref = p.get("x_star")
        if ref is None:
            ref = xq
        err_ours.append(float(np.max(np.abs(x - ref) / (1.0 + np.abs(ref)))))
        err_daqp.append(float(np.max(np.abs(xd - ref) / (1.0 + np.abs(ref)))) if flag == 1 else float("inf"))
        if osqp_every and k % osqp_every == 0:
            form_o = qpgen.osqp_form(p)
            t0 = time.perf_counter()
            xo, _sto = _quiet(qpgen.solve_osqp, p, form_o)
            out["osqp"].append(time.perf_counter() - t0)
            out["ours_on_osqp_subset"].append(out["ours"][-1])
            err_osqp.append(float(np.max(np.abs(xo - ref) / (1.0 + np.abs(ref)))))
    return {"times": {k: np.array(v) for k, v in out.items() if v}, "iterations": np.array(iters),
            "iterations_warm": np.array(iters_warm), "status": np.array(status),
            "float_deviation": np.array(dev_float), "err_ours": np.array(err_ours),
            "err_daqp": np.array(err_daqp), "err_osqp": np.array(err_osqp)}


def _quiet(fn, *args):
    """Run fn with the C-level stdout silenced (OSQP prints notes even when not verbose)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        return fn(*args)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def run_harness(exe: Path, problems: list[dict], repeats: int) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        corpus = Path(tmp) / "corpus.bin"
        results = Path(tmp) / "results.bin"
        qpgen.write_corpus(corpus, problems)
        subprocess.run([str(exe), str(corpus), str(results), str(repeats)], check=True)
        return qpgen.read_results(results)


def arm_size(lib: Path) -> dict:
    """text/data/bss of every object of the ARM core library and the QP part."""
    out = subprocess.run(["arm-none-eabi-size", "-t", str(lib)], check=True, capture_output=True,
                         text=True).stdout
    objects = {}
    total = None
    for line in out.splitlines()[1:]:
        parts = line.split()
        if len(parts) >= 6 and parts[0].isdigit():
            name = re.sub(r"\s*\(ex .*\)$", "", parts[5])
            entry = {"text": int(parts[0]), "data": int(parts[1]), "bss": int(parts[2])}
            if "TOTALS" in line:
                total = entry
            else:
                objects[Path(name).name] = entry
    qp = {k: sum(objects.get(o, {}).get(k, 0) for o in ("qp.o", "linalg.o", "util.o")) for k in ("text", "data", "bss")}
    return {"objects": objects, "total": total, "qp_solver": qp}


# ------------------------------------------------------------------- report

def summarize(corpora: dict[str, list[dict]], repeats: int, harness: dict[str, Path | None],
              arm_lib: Path | None, osqp_every: int) -> dict:
    overhead = call_overhead()
    report: dict = {"repeats": repeats, "osqp_every": osqp_every, "call_overhead_seconds": overhead,
                    "corpora": {}}
    for name, probs in corpora.items():
        if not probs:
            continue
        res = time_solvers(probs, repeats, osqp_every)
        t = res["times"]
        mean = {k: float(np.mean(v)) for k, v in t.items()}
        entry = {
            "count": len(probs),
            "n": [int(min(p["H"].shape[0] for p in probs)), int(max(p["H"].shape[0] for p in probs))],
            "m": [int(min(p["A"].shape[0] for p in probs)), int(max(p["A"].shape[0] for p in probs))],
            "mean_seconds": mean,
            "ratio_to_ours": {k: mean[k] / mean["ours"] for k in ("daqp", "daqp_model", "quadprog", "ours_float")},
            "iterations_max": int(res["iterations"].max()),
            "iterations_mean": float(res["iterations"].mean()),
            "statuses": {qpgen.STATUS_NAMES[int(s)]: int(np.sum(res["status"] == s))
                         for s in np.unique(res["status"])},
            "float_vs_double_max": float(res["float_deviation"].max()),
            "float_vs_double_median": float(np.median(res["float_deviation"])),
            "error_ours_max": float(res["err_ours"].max()),
            "error_daqp_max": float(res["err_daqp"].max()),
            "error_reference": "x* (known optimum)" if "x_star" in probs[0] else "quadprog",
        }
        if "osqp" in mean:
            entry["ratio_to_ours"]["osqp"] = mean["osqp"] / mean["ours_on_osqp_subset"]
            entry["osqp_count"] = int(t["osqp"].size)
            entry["error_osqp_max"] = float(res["err_osqp"].max())
        if res["iterations_warm"].size:
            entry["ratio_to_ours"]["ours_warm"] = mean["ours_warm"] / mean["ours"]
            entry["iterations_warm_mean"] = float(res["iterations_warm"].mean())
            entry["iterations_warm_max"] = int(res["iterations_warm"].max())
        for prec, exe in harness.items():
            if exe is None:
                continue
            hr = run_harness(exe, probs, repeats)
            entry[f"c_{prec}_mean_seconds"] = float(np.mean([r["seconds"] for r in hr]))
            entry[f"c_{prec}_iterations_max"] = int(max(r["iterations"] for r in hr))
        if "c_double_mean_seconds" in entry:
            # Solver-only estimate: daqp's update+solve less its own call overhead, against the C time.
            entry["ratio_daqp_model_less_overhead_to_ours_c"] = (
                (mean["daqp_model"] - overhead["daqp_model"]) / entry["c_double_mean_seconds"])
        report["corpora"][name] = entry
    if arm_lib is not None and arm_lib.exists():
        report["arm_size"] = arm_size(arm_lib)
    return report


def print_table(report: dict) -> None:
    us = 1e6
    print(f"QP benchmark: best of {report['repeats']} calls per QP, mean over the corpus, microseconds")
    print("  ours = auvmpc_qp_solve through cffi; C = the same in bench/qp_harness.c (-O2); warm = the")
    print("  controller's warm start; daqp = daqp.solve, model = daqp.Model update+solve; osqp on every "
          f"{report['osqp_every']}th QP, once")
    cols = ("ours", "C", "C float", "warm", "daqp", "model", "quadprog", "osqp")
    head = f"{'corpus':<7}{'count':>6}{'n':>7}{'m':>8}" + "".join(f"{c:>9}" for c in cols) + \
        f"{'model/ours':>11}{'osqp/ours':>10}{'it max':>7}{'f-d dev':>9}"
    print(head)
    print("-" * len(head))
    for name, e in report["corpora"].items():
        m = e["mean_seconds"]
        vals = [m.get("ours"), e.get("c_double_mean_seconds"), e.get("c_float_mean_seconds"), m.get("ours_warm"),
                m.get("daqp"), m.get("daqp_model"), m.get("quadprog"), m.get("osqp")]
        cells = "".join(f"{v * us:9.1f}" if v is not None else f"{'-':>9}" for v in vals)
        r = e["ratio_to_ours"]
        print(f"{name:<7}{e['count']:>6}{e['n'][0]:>4}-{e['n'][1]:<2}{e['m'][0]:>4}-{e['m'][1]:<3}{cells}"
              f"{r['daqp_model']:11.2f}{r.get('osqp', float('nan')):10.0f}{e['iterations_max']:7d}"
              f"{e['float_vs_double_max']:9.1e}")
    ov = report["call_overhead_seconds"]
    print("call overhead on a trivial QP (us): " + ", ".join(f"{k} {v * us:.1f}" for k, v in ov.items()))
    for name, e in report["corpora"].items():
        if "ratio_daqp_model_less_overhead_to_ours_c" in e:
            print(f"  {name}: (daqp model - its overhead) / ours in C = "
                  f"{e['ratio_daqp_model_less_overhead_to_ours_c']:.2f}")
    if "arm_size" in report:
        sz = report["arm_size"]
        print(f"arm-none-eabi-size: core library text {sz['total']['text']} B, data {sz['total']['data']} B, "
              f"bss {sz['total']['bss']} B; QP solver (qp.o + linalg.o + util.o) text {sz['qp_solver']['text']} B")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=400, help="random QPs in the corpus")
    ap.add_argument("--scenarios", default="paper-none,paper-current,paper-random",
                    help="comma-separated scenarios to record the closed-loop QPs from ('' for none)")
    ap.add_argument("--duration", type=float, default=None, help="seconds of each recorded run (default: scenario's)")
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--osqp-every", type=int, default=8, help="run OSQP on every k-th QP (0: never)")
    ap.add_argument("--harness-double", type=Path, default=None)
    ap.add_argument("--harness-float", type=Path, default=None)
    ap.add_argument("--arm-lib", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "bench" / "qp.json")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.random < 0 or args.osqp_every < 0:
        ap.error("--repeats must be >= 1, --random and --osqp-every >= 0")

    corpora: dict[str, list[dict]] = {"random": qpgen.random_corpus(2026, args.random)}
    recorded_note = "closed-loop corpus not recorded"
    names = [s for s in args.scenarios.split(",") if s]
    if names:
        rec = record_closed_loop(names, args.duration)
        corpora["outer"] = [r for r in rec if r["kind"] == "outer"]
        corpora["inner"] = [r for r in rec if r["kind"] == "inner"]
        mismatch = sum(1 for r in corpora["inner"] if not r.get("matches_controller", True))
        recorded_note = (f"recorded along the spiral from {', '.join(names)}: {len(corpora['outer'])} outer and "
                         f"{len(corpora['inner'])} inner QPs; inner QPs differing from the controller's own: {mismatch}")
    report = summarize(corpora, args.repeats, {"double": args.harness_double, "float": args.harness_float},
                       args.arm_lib, args.osqp_every)
    report["closed_loop"] = recorded_note
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(recorded_note)
    print_table(report)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
