"""The force-increment study (auvmpc.slewstudy): its model, its exact bounded MPC, its finding."""

import numpy as np
import pytest
from auvmpc import slewstudy as ss

scipy_linalg = pytest.importorskip("scipy.linalg")
scipy_optimize = pytest.importorskip("scipy.optimize")


def test_zoh_is_the_exact_discretisation():
    ax = ss.Axes.paper()
    for i in range(2):
        m, d = float(ax.m[i]), float(ax.d_lin[i])
        ad, bd = ss._zoh(m, d)
        blk = np.zeros((3, 3))
        blk[:2, :2] = np.array([[0.0, 1.0], [0.0, -d / m]]) * ss.TS
        blk[:2, 2] = np.array([0.0, 1.0 / m]) * ss.TS
        e = scipy_linalg.expm(blk)
        assert np.allclose(ad, e[:2, :2], rtol=1e-12, atol=1e-14)
        assert np.allclose(bd, e[:2, 2], rtol=1e-12, atol=1e-14)


def test_the_bounded_mpc_solves_its_qp_exactly():
    """Its first move equals an independent box-QP solver's, bound active or not."""
    ax = ss.Axes.paper()
    w = (1e4, 1e2, 1e-2)
    ctl = ss.constrained_mpc(ax, *w, horizon=8, iters=3000)
    mats = []  # the same QP built independently: stacked predictions by simulation of unit moves
    for i in range(2):
        ad, bd = ss._zoh(float(ax.m[i]), float(ax.d_lin[i]))
        mats.append((ad, bd))

    def cost(z, x0, ad, bd):
        p, v, tau = x0
        x = np.array([p, v])
        c = 0.0
        for dz in z:
            tau = tau + dz
            x = ad @ x + bd * tau
            c += w[0] * x[0] ** 2 + w[1] * x[1] ** 2 + w[2] * dz**2
        return c

    rng = np.random.default_rng(7)
    for state_scale in (0.01, 0.3):  # small: interior; large: the bound binds
        p = rng.normal(0, state_scale, 2)
        v = rng.normal(0, state_scale, 2)
        tau = rng.normal(0, 20.0, 2)
        got = ctl(p, v, tau) - tau
        for i, (ad, bd) in enumerate(mats):
            ref = scipy_optimize.minimize(
                cost, np.zeros(8), args=((p[i], v[i], tau[i]), ad, bd), method="L-BFGS-B",
                bounds=[(-ss.DU, ss.DU)] * 8, options={"ftol": 1e-15, "gtol": 1e-10, "maxiter": 20000},
            )
            assert abs(got[i] - ref.x[0]) <= 1e-3 * ss.DU
            assert abs(got[i]) <= ss.DU + 1e-9
        if state_scale == 0.3:
            assert np.abs(got).max() == pytest.approx(ss.DU)  # the bound was active


def test_unbounded_tsmc_steps_past_the_bound_and_errs_least():
    ax = ss.Axes.paper()
    draws = np.random.default_rng(3).normal(0.0, ss.SIGMA, (120, 2))
    d = ss.TSMC_DEFAULTS
    base = ss.tsmc(ax, d["beta"][0], d["k"][0], d["phi"][0], d["p_over_q"])
    steps = []

    def recording(p, v, tau):
        t = np.clip(base(p, v, tau), -ss.TAU_MAX, ss.TAU_MAX)
        steps.append(np.abs(t - tau))
        return t

    free = ss.simulate(ax, recording, draws, None)
    assert np.percentile(np.vstack(steps), 95) > ss.DU  # it asks for more than the paper allows
    bounded = ss.simulate(ax, base, draws, ss.DU)
    mpc = ss.simulate(ax, ss.constrained_mpc(ax, 3e4, 1e3, 1e-2, iters=200), draws, ss.DU)
    assert free < bounded and free < mpc
    assert 0.0 < free < 0.05 and mpc < 0.1  # nothing runs away


def test_the_command_prints_every_row(capsys):
    assert ss.main(["--quick", "--seeds", "1", "--samples", "60"]) == 0
    out = capsys.readouterr().out
    for label in ("TSMC, no bound", "TSMC, the bound", "TSMC retuned for the bound", "constrained MPC, the bound"):
        assert label in out
    with pytest.raises(SystemExit):
        ss.main(["--seeds", "0"])
