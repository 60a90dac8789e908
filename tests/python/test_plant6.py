"""The 6-DOF plant (auvmpc.plant.Plant6, dynamics6) of the presets that simulate roll, against an
evaluation of the 6-DOF equations written here from Fossen (2011) in Newton-Euler form (eqs. 3.37,
3.38 for the rigid body about the origin, 6.54 for the diagonal added mass, 4.6 for the restoring
couple, the zyx Euler kinematics built from elementary rotations and the body current's rate by a
finite difference), not from plant.py; the paper keeps its 5-DOF plant; a BlueROV2 Heavy run
whose roll stays bounded."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from auvmpc import plant as pl
from auvmpc import scenarios, sil, simcore, vehicles
from auvmpc.thrusters import Thrusters

BLUE = "bluerov2-heavy"


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _rot(phi, th, ps):
    return _rz(ps) @ _ry(th) @ _rx(phi)


def reference_derivative(s, tau6, vc, pre: vehicles.Preset, zg: float = 0.0):
    """d/dt [x y z phi theta psi u v w p q r] from the equations (independent of plant.py)."""
    md, ro = pre.model, pre.roll
    m = md["m"]
    io = np.diag([ro["ix"], md["iy"], md["iz"]])  # about the origin
    rg = np.array([0.0, 0.0, zg])
    phi, th, ps = s[3:6]
    r = _rot(phi, th, ps)
    v1, w = s[6:9], s[9:12]
    # the body-frame current and its rate along the attitude's motion (central difference)
    tmat = np.array(
        [
            [1, math.sin(phi) * math.tan(th), math.cos(phi) * math.tan(th)],
            [0, math.cos(phi), -math.sin(phi)],
            [0, math.sin(phi) / math.cos(th), math.cos(phi) / math.cos(th)],
        ]
    )
    att_dot = tmat @ w
    h = 1e-6
    nc = r.T @ vc
    nc_dot = ((_rot(*(s[3:6] + h * att_dot)).T - _rot(*(s[3:6] - h * att_dot)).T) @ vc) / (2 * h)
    vr = v1 - nc
    # rigid body, Newton-Euler about the origin: M_RB nu_dot + n_RB = tau
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = m * np.eye(3)
    m_rb[:3, 3:] = -m * np.array([[0, -rg[2], rg[1]], [rg[2], 0, -rg[0]], [-rg[1], rg[0], 0]])
    m_rb[3:, :3] = -m_rb[:3, 3:]
    m_rb[3:, 3:] = io
    n_rb = np.concatenate(
        [m * (np.cross(w, vr) + np.cross(w, np.cross(w, rg))), np.cross(w, io @ w) + m * np.cross(rg, np.cross(w, vr))]
    )
    xu, yv, zw, kp, mq, nr = md["x_udot"], md["y_vdot"], md["z_wdot"], ro["k_pdot"], md["m_qdot"], md["n_rdot"]
    u, v, ww = vr
    p, q, rr = w
    c_a = np.array(
        [
            [0, 0, 0, 0, -zw * ww, yv * v],
            [0, 0, 0, zw * ww, 0, -xu * u],
            [0, 0, 0, -yv * v, xu * u, 0],
            [0, -zw * ww, yv * v, 0, -nr * rr, mq * q],
            [zw * ww, 0, -xu * u, nr * rr, 0, -kp * p],
            [-yv * v, xu * u, 0, -mq * q, kp * p, 0],
        ]
    )
    nu_r = np.concatenate([vr, w])
    dl = np.array([*md["d_lin"][:3], ro["k_p"], *md["d_lin"][3:]])
    dq = np.array([*md["d_quad"][:3], ro["k_pp"], *md["d_quad"][3:]])
    d = (dl + dq * np.abs(nu_r)) * nu_r
    g = np.array([0, 0, 0, ro["w_gmt"] * math.cos(th) * math.sin(phi), md["w_gml"] * math.sin(th), 0])
    mtot = m_rb + np.diag([-xu, -yv, -zw, -kp, -mq, -nr])
    nu_r_dot = np.linalg.solve(mtot, np.asarray(tau6) - n_rb - c_a @ nu_r - d - g)
    nu_dot = nu_r_dot + np.concatenate([nc_dot, np.zeros(3)])
    return np.concatenate([r @ v1, att_dot, nu_dot])


def _random_state(rng):
    s = np.zeros(12)
    s[:3] = rng.uniform(-5, 5, 3)
    s[3:6] = [rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6), rng.uniform(-3, 3)]
    s[6:9] = rng.uniform(-1.0, 1.0, 3)
    s[9:12] = rng.uniform(-0.8, 0.8, 3)
    return s


def test_dynamics6_against_the_newton_euler_equations():
    pre = vehicles.preset(BLUE)
    assert pre.six_dof and pre.roll["ix"] == 0.26 and pre.roll["k_pdot"] == -0.189 and pre.roll["k_pp"] == 1.19
    params = pl.VehicleParams.from_preset(BLUE)
    roll = pl.RollParams(**pre.roll)
    rng = np.random.default_rng(7)
    for _ in range(40):
        s = _random_state(rng)
        tau6 = rng.uniform(-40, 40, 6)
        vc = rng.uniform(-0.3, 0.3, 3)
        got = pl.dynamics6(s, tau6, vc, params, roll)
        want = reference_derivative(s, tau6, vc, pre)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)


def test_dynamics6_with_a_cg_below_the_origin():
    """The CG offset's blocks of M_RB and its Coriolis terms (Kirchhoff's form in the plant)."""
    pre = vehicles.preset(BLUE)
    params = pl.VehicleParams.from_preset(BLUE, {"zg": 0.02})
    roll = pl.RollParams(**pre.roll)
    rng = np.random.default_rng(8)
    for _ in range(20):
        s, tau6, vc = _random_state(rng), rng.uniform(-40, 40, 6), rng.uniform(-0.3, 0.3, 3)
        np.testing.assert_allclose(pl.dynamics6(s, tau6, vc, params, roll),
                                   reference_derivative(s, tau6, vc, pre, zg=0.02), rtol=1e-6, atol=1e-6)


def test_without_roll_the_six_dof_equations_are_the_five_dof_plants():
    """phi = p = 0, no current: the other ten derivatives equal the 5-DOF plant's."""
    params = pl.VehicleParams.from_preset(BLUE)
    roll = pl.RollParams(**vehicles.preset(BLUE).roll)
    rng = np.random.default_rng(9)
    for _ in range(10):
        s6 = _random_state(rng)
        s6[3] = s6[9] = 0.0
        tau5 = rng.uniform(-40, 40, 5)
        tau6 = np.array([tau5[0], tau5[1], tau5[2], 0.0, tau5[3], tau5[4]])
        five = pl.dynamics(s6[[0, 1, 2, 4, 5, 6, 7, 8, 10, 11]], tau5, np.zeros(3), params)
        six = pl.dynamics6(s6, tau6, np.zeros(3), params, roll)
        np.testing.assert_allclose(six[[0, 1, 2, 4, 5, 6, 7, 8, 10, 11]], five, rtol=1e-12, atol=1e-12)


def test_plant6_step_is_rk4_of_the_equations_with_the_allocations_roll_moment():
    pre = vehicles.preset(BLUE)
    s0 = np.zeros(10)
    s0[2] = 3.0
    plant = pl.make_plant(pl.VehicleParams.from_preset(BLUE), 0.05, s0, BLUE, roll_hold=False)
    assert isinstance(plant, pl.Plant6) and plant.roll_gains is None
    # the allocation's roll moment: the firmware's pseudo-inverse (Thrusters.pinv) and the layout
    thr = Thrusters("double", 0.0, vehicle=BLUE)
    k_row = np.array([p[1] * d[2] - p[2] * d[1] for p, d in zip(pre.positions, pre.directions)])
    np.testing.assert_allclose(plant.k_of_tau, k_row @ thr.pinv, atol=1e-9)
    tau = np.array([20.0, -10.0, 15.0, 1.0, -2.0])
    k = float(k_row @ thr.pinv @ tau)
    assert abs(k) > 0.1  # this tau's minimum-norm thrusts do roll the vehicle
    tau6 = [tau[0], tau[1], tau[2], k, tau[3], tau[4]]
    vc = np.array([0.2, 0.1, 0.0])
    s = np.zeros(12)
    s[2] = 3.0
    for _ in range(5):
        f = lambda x: reference_derivative(x, tau6, vc, pre)
        k1 = f(s)
        k2 = f(s + 0.025 * k1)
        k3 = f(s + 0.025 * k2)
        k4 = f(s + 0.05 * k3)
        s = s + 0.05 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        plant.step(tau, vc)
    np.testing.assert_allclose(plant.full, s, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(plant.state, s[[0, 1, 2, 4, 5, 6, 7, 8, 10, 11]])
    assert plant.phi_log[-1] == plant.full[3] and abs(s[3]) > 0.01


def test_the_paper_keeps_its_five_dof_plant():
    p = pl.make_plant(pl.VehicleParams(), 0.05, np.zeros(10), "paper")
    assert type(p) is pl.Plant
    assert type(pl.make_plant(pl.VehicleParams.from_preset(BLUE), 0.05, np.zeros(10), BLUE, dof=5)) is pl.Plant
    with pytest.raises(ValueError, match="plant dof: expected 5 or 6"):
        pl.make_plant(pl.VehicleParams(), 0.05, np.zeros(10), "paper", dof=4)


def test_a_bluerov2_station_run_keeps_its_roll_bounded(monkeypatch):
    """The designed MPC (5-DOF model) on the 6-DOF plant with the current: the allocation's roll
    row holds roll near zero (without it the vehicle heels about 0.5 rad against this current)."""
    made = []
    real = simcore.make_plant

    def spy(*a, **k):
        made.append(real(*a, **k))
        return made[-1]

    monkeypatch.setattr(simcore, "make_plant", spy)
    scn = scenarios.load("bluerov2-station")
    res = sil.run(scn, "dlmpc", precision="double")  # 120 s
    assert len(made) == 1 and isinstance(made[0], pl.Plant6) and made[0].roll_gains == pl.roll_gains_default()
    phi = np.array(made[0].phi_log)
    assert len(phi) == 2400 and np.isfinite(phi).all()
    assert np.max(np.abs(phi[200:])) < 0.05, np.max(np.abs(phi[200:]))  # rad, after the first 10 s
    # the roll moment is the stabiliser's: -kp phi - kd p at the control steps, held
    kp, kd, kmax = made[0].roll_gains
    assert kp > 0 and kd > 0 and kmax > 0
    assert np.max(np.abs(made[0].k_log)) <= kmax
    assert res.metrics["position_error"]["mean"] < 0.002  # measured 0.0001 m


def test_a_scenario_picks_the_plant_with_plant_dof(monkeypatch):
    made = []
    real = simcore.make_plant
    monkeypatch.setattr(simcore, "make_plant", lambda *a, **k: made.append(real(*a, **k)) or made[-1])
    base = {"duration": 2.0, "metric_start": 1.0, "trajectory": {"type": "station", "position": [0.0, 0.0, 3.0]},
            "initial": {"eta": [0.0, 0.0, 3.0, 0.0, 0.0]}, "vehicle": BLUE}
    for dof, kind in ((None, pl.Plant6), (5, pl.Plant), (6, pl.Plant6)):
        d = copy.deepcopy(base)
        if dof is not None:
            d["plant"] = {"dof": dof}
        sil.run(scenarios.from_dict(d), "dlmpc", precision="double")
        assert type(made[-1]) is kind, (dof, made[-1])
    with pytest.raises(scenarios.ScenarioError, match=r"key 'plant.dof' = 4: expected 5 or 6"):
        scenarios.from_dict({**base, "plant": {"dof": 4}})
