"""The firmware's QP solver (firmware/src/qp*.c) through the cffi binding.

Random QPs with a known optimum (bench/qpgen.py: SPD H with condition numbers
up to 1e6, 5..40 variables, up to 200 rows, a chosen active set with positive
multipliers) are solved in double and in float and cross-checked against
quadprog and daqp on the same data.

Tolerances:
* double: |x - x*| <= 1e-6 (1 + |x*|) componentwise.
* float: |x - x*| <= FLOAT_FACTOR * eps_float * cond(H) * (1 + |x*|). Rounding
  the data alone to float moves the optimum by up to about cond(H) * eps_float
  relative; the solver's own float arithmetic adds the same order. The
  observed worst ratio over this corpus is 15.5 (see docs/qp.md).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from auvmpc.native import solve_qp

ROOT = Path(__file__).resolve().parents[2]


def _load_qpgen():
    spec = importlib.util.spec_from_file_location("qpgen", ROOT / "bench" / "qpgen.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("qpgen", mod)
    spec.loader.exec_module(mod)
    return mod


qpgen = _load_qpgen()

EPS_FLOAT = float(np.finfo(np.float32).eps)
FLOAT_FACTOR = 100.0
N_RANDOM = 2000


def _solve(p, **kw):
    return solve_qp(p["H"], p["f"], p["A"], p["b"], p["lb"], p["ub"], **kw)


def _rel_err(x, x_star):
    return float(np.max(np.abs(np.asarray(x) - x_star) / (1.0 + np.abs(x_star))))


@pytest.fixture(scope="module")
def corpus():
    return qpgen.random_corpus(seed=20261213, count=N_RANDOM, n_range=(5, 40), m_max=200, cond_max=1e6)


def test_corpus_is_what_it_claims(corpus):
    """The generator really spans the advertised sizes and conditioning, and x* is a KKT point."""
    ns = [p["H"].shape[0] for p in corpus]
    ms = [p["A"].shape[0] for p in corpus]
    conds = [np.linalg.cond(p["H"]) for p in corpus[:200]]
    assert min(ns) == 5 and max(ns) == 40
    assert max(ms) >= 190
    assert max(conds) > 1e5
    assert sum(len(p["active"]) for p in corpus) > 5 * len(corpus)
    p = corpus[0]
    assert np.all(p["A"] @ p["x_star"] <= p["b"] + 1e-12)
    assert np.all(p["x_star"] >= p["lb"] - 1e-12) and np.all(p["x_star"] <= p["ub"] + 1e-12)


def test_random_double_matches_known_optimum_and_references(corpus):
    worst = 0.0
    worst_ref = 0.0
    max_iter_seen = 0
    for k, p in enumerate(corpus):
        res = _solve(p)
        assert res.status == "optimal", f"problem {k}: {res.status}"
        err = _rel_err(res.x, p["x_star"])
        assert err <= 1e-6, f"problem {k}: error {err:.3g} (cond {p['cond']:.3g})"
        worst = max(worst, err)
        max_iter_seen = max(max_iter_seen, res.iterations)
        # Same optimum as the solvers of the same family (quadprog) and of the
        # primal active-set kind (daqp), on the same data.
        if k % 4 == 0:
            x_qp = qpgen.solve_quadprog(p)
            # daqp's default primal_tol (1e-6) is looser than this test.
            x_da, flag = qpgen.solve_daqp(p, primal_tol=1e-10)
            assert flag == 1, f"problem {k}: daqp exitflag {flag}"
            worst_ref = max(worst_ref, _rel_err(res.x, x_qp), _rel_err(res.x, x_da))
        # The final active set is the constructed one (multipliers >= 0.1, slacks >= 0.1).
        if k % 10 == 0:
            assert sorted(res.active) == p["active"], f"problem {k}"
            assert np.all(res.multipliers > 0)
    assert worst_ref <= 1e-6
    assert max_iter_seen < 4 * 40 + 4 * 200


def test_random_float_within_conditioning_tolerance(corpus):
    ratios = []
    for k, p in enumerate(corpus[::2]):
        res = _solve(p, precision="float")
        assert res.status in ("optimal", "iteration_limit"), f"problem {2 * k}: {res.status}"
        cond = np.linalg.cond(p["H"])
        tol = FLOAT_FACTOR * EPS_FLOAT * cond
        err = _rel_err(res.x, p["x_star"])
        assert err <= tol, f"problem {2 * k}: float error {err:.3g} > {tol:.3g} (cond {cond:.3g})"
        ratios.append(err / (EPS_FLOAT * cond))
    # Well-conditioned problems are solved to a few float epsilons.
    well = [r for r, p in zip(ratios, corpus[::2]) if p["cond"] < 10]
    assert well and max(well) < FLOAT_FACTOR


def test_objective_and_multipliers_are_consistent(corpus):
    """objective = 1/2 x'Hx + f'x; stationarity Hx + f + sum lambda_i n_i = 0 on the active set."""
    for p in corpus[:100]:
        res = _solve(p)
        x = res.x
        n = len(x)
        assert res.objective == pytest.approx(0.5 * x @ p["H"] @ x + p["f"] @ x, rel=1e-9, abs=1e-9)
        grad = p["H"] @ x + p["f"]
        for idx, lam in zip(res.active, res.multipliers):
            if idx < n:
                grad[idx] -= lam
            elif idx < 2 * n:
                grad[idx - n] += lam
            else:
                grad += lam * p["A"][idx - 2 * n]
        assert np.max(np.abs(grad)) <= 1e-6 * (1 + np.max(np.abs(p["f"])))


def test_warm_start_gives_the_cold_answer(corpus):
    rng = np.random.default_rng(5)
    for p in corpus[:200]:
        cold = _solve(p)
        n = p["H"].shape[0]
        ncon = 2 * n + p["A"].shape[0]
        same = _solve(p, warm=cold.active)
        assert same.status == "optimal" and same.iterations == 0
        np.testing.assert_allclose(same.x, cold.x, rtol=1e-9, atol=1e-9)
        # A perturbed guess: half of the right set plus random other constraints.
        guess = list(cold.active[: len(cold.active) // 2]) + list(rng.integers(0, ncon, size=n // 2))
        warm = _solve(p, warm=guess)
        assert warm.status == "optimal"
        np.testing.assert_allclose(warm.x, cold.x, rtol=1e-8, atol=1e-8)
        # In float too (the warm phase's equality solve differs from the cold path).
        cold_f = _solve(p, precision="float")
        warm_f = _solve(p, precision="float", warm=guess)
        assert warm_f.status == cold_f.status == "optimal"
        tol = FLOAT_FACTOR * EPS_FLOAT * p["cond"]
        assert _rel_err(warm_f.x, cold_f.x) <= tol


def test_deterministic_bits(corpus):
    for precision in ("double", "float"):
        a = _solve(corpus[3], precision=precision)
        b = _solve(corpus[3], precision=precision)
        assert a.x.tobytes() == b.x.tobytes()
        assert a.iterations == b.iterations and a.active == b.active


def test_statuses():
    h = np.eye(2)
    f = np.zeros(2)
    # infeasible: x0 <= -1 and x0 >= 1
    res = solve_qp(h, f, np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-1.0, -1.0]))
    assert res.status == "infeasible"
    res = solve_qp(h, f, lb=[0.0, 1.0], ub=[1.0, 0.0], A=None, b=None)
    assert res.status == "infeasible"
    # not convex
    res = solve_qp(np.array([[1.0, 0.0], [0.0, -1.0]]), f)
    assert res.status == "not_convex"
    # iteration limit
    p = qpgen.random_qp(np.random.default_rng(1), 20, 60, 1e3, active_frac=1.0)
    full = _solve(p)
    assert full.iterations > 2
    limited = _solve(p, max_iter=2)
    assert limited.status == "iteration_limit" and limited.iterations == 2
    # infinite bounds are absent bounds
    res = solve_qp(h, np.array([-3.0, 1.0]), lb=[-np.inf, -np.inf], ub=[np.inf, 2.0])
    assert res.status == "optimal"
    np.testing.assert_allclose(res.x, [3.0, -1.0])


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"H": np.array([[np.nan, 0.0], [0.0, 1.0]])}, "H"),
        ({"H": np.array([[1.0, 0.0], [np.inf, 1.0]])}, "H"),
        ({"f": np.array([0.0, np.nan])}, "f"),
        ({"A": np.array([[np.inf, 0.0]])}, "A"),
        ({"b": np.array([np.nan])}, "b"),
        ({"lb": np.array([np.nan, 0.0])}, "lb"),
        ({"ub": np.array([0.0, np.nan])}, "ub"),
        ({"f": np.zeros(3)}, "f"),
        ({"H": np.zeros((2, 3))}, "H"),
        ({"H": np.zeros((60, 60)), "f": np.zeros(60), "A": np.zeros((1, 60))}, "H"),
        ({"A": np.zeros((500, 2)), "b": np.zeros(500)}, "A"),
    ],
)
def test_bad_input_raises_naming_the_argument(kwargs, name):
    args = {"H": np.eye(2), "f": np.zeros(2), "A": np.array([[1.0, 1.0]]), "b": np.array([1.0]),
            "lb": None, "ub": None}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        solve_qp(args["H"], args["f"], args["A"], args["b"], args["lb"], args["ub"])


# ------------------------------------------------------------------ properties

from hypothesis import given, settings
from hypothesis import strategies as st


@st.composite
def small_qps(draw):
    """Random small QPs that may be infeasible: SPD H, random rows and boxes."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(1, 8))
    m = draw(st.integers(0, 12))
    cond = 10.0 ** draw(st.floats(0.0, 4.0))
    h = qpgen.random_spd(rng, n, cond)
    f = rng.standard_normal(n) * 3
    a = rng.standard_normal((m, n))
    b = rng.standard_normal(m)
    lb = np.where(rng.random(n) < 0.5, -rng.random(n) - 0.2, -np.inf)
    ub = np.where(rng.random(n) < 0.5, rng.random(n) + 0.2, np.inf)
    return {"H": h, "f": f, "A": a, "b": b, "lb": lb, "ub": ub}


@settings(max_examples=300, deadline=None)
@given(small_qps())
def test_property_same_verdict_and_optimum_as_quadprog(p):
    """Optimal with quadprog's objective and a feasible x, or infeasible exactly when quadprog says so."""
    res = _solve(p)
    try:
        x_ref = qpgen.solve_quadprog(p)
        feasible = True
    except ValueError as exc:  # quadprog: "constraints are inconsistent, no solution"
        assert "inconsistent" in str(exc)
        feasible = False
    if not feasible:
        assert res.status == "infeasible"
        return
    assert res.status == "optimal"
    obj_ref = 0.5 * x_ref @ p["H"] @ x_ref + p["f"] @ x_ref
    assert res.objective == pytest.approx(obj_ref, rel=1e-8, abs=1e-8)
    x = res.x
    assert np.all(p["A"] @ x <= p["b"] + 1e-9)
    assert np.all(x >= p["lb"] - 1e-9) and np.all(x <= p["ub"] + 1e-9)
    assert np.all(res.multipliers >= 0)


# ------------------------------------------------------------------ C harness

def test_c_harness_reads_the_corpus_and_agrees_with_the_binding(tmp_path, corpus):
    """bench/qp_harness.c (built here, -O2) solves a corpus file to the binding's answers."""
    import shutil
    import subprocess

    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("no host C compiler")
    exe = tmp_path / "qp_harness"
    src = [ROOT / "bench" / "qp_harness.c"] + [ROOT / "firmware" / "src" / f for f in ("qp.c", "qp_active.c", "qp_factor.c", "linalg.c", "linalg_rot.c", "util.c")]
    subprocess.run([cc, "-std=c99", "-O2", "-I", str(ROOT / "firmware" / "include"), *map(str, src), "-lm",
                    "-o", str(exe)], check=True)
    probs = corpus[:40]
    qpgen.write_corpus(tmp_path / "c.bin", probs)
    subprocess.run([str(exe), str(tmp_path / "c.bin"), str(tmp_path / "r.bin"), "2"], check=True)
    results = qpgen.read_results(tmp_path / "r.bin")
    assert len(results) == len(probs)
    for p, r in zip(probs, results):
        res = _solve(p)
        assert r["status"] == res.status == "optimal"
        assert r["iterations"] == res.iterations
        assert r["seconds"] > 0
        np.testing.assert_array_equal(r["x"], res.x)  # same code, same flags class: same bits
    bad = tmp_path / "bad.bin"
    bad.write_bytes(b"XXXX")
    proc = subprocess.run([str(exe), str(bad), str(tmp_path / "r2.bin")], check=False, capture_output=True,
                          text=True)
    assert proc.returncode != 0 and "not a version-1 QP corpus" in proc.stderr
