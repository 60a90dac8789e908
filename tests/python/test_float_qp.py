"""The single-precision core flies the BlueROV2 Heavy preset (docs/mpc.md, "The float build: badly
scaled and nearly singular Hessians").

At Ts = 0.1 s this vehicle's condensed inner Hessian has diagonal entries from 1 (the soft
bounds' slack) to about 2.5e6 (the thrust increments): a Cholesky test against 16 eps times the
largest diagonal entry (1.9e-6 of it in float) called the slack's pivot zero, and the float
build's inner QP was "not convex" at almost every step. The pivot test is now relative to each
column's own diagonal; the survey's turns also make H singular to float precision (scaled
smallest eigenvalue about 1e-7), which the inner loop's Levenberg retry handles. Checked here: the
first step's QP itself (its scales, the float solve against double's), and closed loops in SIL
in float against the same runs in double.
"""

from __future__ import annotations

import numpy as np
import pytest
from auvmpc import scenarios, sil
from auvmpc.native import solve_qp


def _qp_of_last_step(ctl):
    """The QP the controller's last loop built (the inner one after a step), as float64 arrays."""
    p = ctl.ctl.cdata.qp_prob
    n, m = int(p.n), int(p.m)
    h = np.array([p.H[i] for i in range(n * n)], dtype=float).reshape(n, n)
    h = np.tril(h) + np.tril(h, -1).T
    vec = lambda arr, k: np.array([arr[i] for i in range(k)], dtype=float)
    a = np.array([p.A[i] for i in range(m * n)], dtype=float).reshape(m, n)
    return h, vec(p.f, n), a, vec(p.b, m), vec(p.lb, n), vec(p.ub, n)


def test_the_first_inner_qp_is_badly_scaled_and_solved_in_float():
    scn = scenarios.load("bluerov2-spiral")
    ctl, _ = sil.build_controller(scn, "dlmpc", "float")
    out = ctl.step(0.0, scn.eta0, np.zeros(5), scn.trajectory, np.array([0.3, 0.0, 0.0]))
    assert out.inner.status == "optimal" and not out.inner.held
    h, f, a, b, lb, ub = _qp_of_last_step(ctl)
    d = np.diag(h)
    eps32 = float(np.finfo(np.float32).eps)
    # the cause: the slack's diagonal is below 16 eps of the largest (the old test's threshold) ...
    assert d[-1] == 1.0 and d[-1] < 16 * eps32 * d.max()
    # ... while H scaled to a unit diagonal is not singular in float (smallest eigenvalue about
    # 32 eps here: the moves of the four blocks act alike over the 40 steps)
    s = h / np.sqrt(np.outer(d, d))
    assert np.linalg.eigvalsh(s).min() > 16 * eps32
    lo = np.where(lb <= -1e30, -np.inf, lb)
    hi = np.where(ub >= 1e30, np.inf, ub)
    r32 = solve_qp(h, f, a, b, lo, hi, precision="float")
    r64 = solve_qp(h, f, a, b, lo, hi, precision="double")
    assert r32.status == "optimal" and r64.status == "optimal"
    # the first increment (what the loop applies), in du_max units
    assert np.abs(r32.x[:5] - r64.x[:5]).max() < 1e-2 * max(1.0, np.abs(r64.x[:5]).max())


# (scenario, duration): the survey's whole run has its turns (H singular to float precision there)
RUNS = [("bluerov2-spiral", 80.0), ("bluerov2-station", None), ("bluerov2-survey", None)]


@pytest.mark.parametrize("name,duration", RUNS)
def test_bluerov2_flies_in_float_as_in_double(name, duration):
    scn = scenarios.load(name)
    res = {p: sil.run(scn, "dlmpc", precision=p, duration=duration).metrics for p in ("double", "float")}
    for p, m in res.items():
        for loop in ("outer", "inner"):
            q = m["qp"][loop]
            assert set(q["status"]) == {"optimal"}, (p, loop, q["status"])
            assert q["held"] == 0 and q["fallback"] == 0, (p, loop, q)
    e64, e32 = res["double"]["position_error"], res["float"]["position_error"]
    assert 0 < e64["mean"] < 1e-3, e64
    # float's rounding costs at most 15 % of double's mean error (measured: +0.3 % to +9 %)
    assert e32["mean"] <= 1.15 * e64["mean"], (e32, e64)
    assert e32["max"] <= 1.5 * e64["max"] + 1e-4, (e32, e64)
