"""Plant: what it must conserve, how the current enters, analytic steady states."""

import math

import numpy as np
import pytest
from auvmpc import plant as pl


def _run(state, tau, current, p, seconds, dt=0.05):
    x = np.asarray(state, dtype=float)
    for _ in range(round(seconds / dt)):
        x = pl.rk4_step(x, tau, current, p, dt)
    return x


def test_coasting_vehicle_slows_down_and_energy_decays():
    p = pl.VehicleParams()
    x = np.array([0, 0, 0, 0.1, 0.3, 1.0, 0.3, -0.2, 0.02, -0.04])
    zero5, zero3 = np.zeros(5), np.zeros(3)
    energies = []
    speeds = []
    for _ in range(200):  # 10 s
        energies.append(pl.kinetic_energy(p, x[5:]) + pl.potential_energy(p, x[:5]))
        speeds.append(np.linalg.norm(x[5:8]))
        x = pl.rk4_step(x, zero5, zero3, p, 0.05)
    assert np.all(np.diff(energies) < 0), "energy must decay monotonically without thrust or current"
    assert speeds[-1] < 0.05 * speeds[0]
    assert np.all(np.diff(speeds) < 0)


def test_coriolis_does_no_work():
    p = pl.VehicleParams()
    rng = np.random.default_rng(3)
    for _ in range(20):
        nu = rng.normal(size=5)
        c = pl.coriolis_matrix(p, nu)
        assert abs(nu @ c @ nu) < 1e-9
        assert np.allclose(c, -c.T)


def test_dynamics_matches_matrix_form():
    p = pl.VehicleParams(m=190.0, d_quad=(90.0, 210.0, 190.0, 95.0, 105.0))
    rng = np.random.default_rng(5)
    for _ in range(10):
        eta = np.concatenate([rng.normal(size=3), rng.uniform(-0.5, 0.5, 2)])
        nu = rng.normal(size=5) * 0.5
        tau = rng.normal(size=5) * 50
        vc = np.array([0.2, -0.1, 0.05])
        nu_r = nu - pl.current_body(eta, vc)
        nu_r_dot = np.linalg.solve(
            pl.mass_matrix(p),
            tau
            - pl.coriolis_matrix(p, nu_r) @ nu_r
            - pl.damping_matrix(p, nu_r) @ nu_r
            - pl.restoring(p, eta),
        )
        eta_dot = pl.kinematics_j(eta) @ nu
        h = 1e-6
        nu_c_dot = (pl.current_body(eta + h * eta_dot, vc) - pl.current_body(eta - h * eta_dot, vc)) / (2 * h)
        got = pl.dynamics(np.concatenate([eta, nu]), tau, vc, p)
        assert np.allclose(got[:5], eta_dot, atol=1e-12)
        assert np.allclose(got[5:], nu_r_dot + nu_c_dot, atol=1e-7)


def test_current_enters_as_relative_velocity():
    """Drifting with the water, no thrust: no hydrodynamic force, so no acceleration."""
    p = pl.VehicleParams()
    vc = np.array([0.15, 0.15, 0.0])
    eta = np.array([1.0, 2.0, 3.0, 0.0, 0.7])
    nu = pl.current_body(eta, vc)
    xdot = pl.dynamics(np.concatenate([eta, nu]), np.zeros(5), vc, p)
    assert np.allclose(xdot[5:], 0.0, atol=1e-12)
    assert np.allclose(xdot[:3], vc, atol=1e-12)
    # at rest over ground in the same current the water pushes it along the current
    xdot = pl.dynamics(np.concatenate([eta, np.zeros(5)]), np.zeros(5), vc, p)
    # (per body axis: added mass and damping differ between surge and sway)
    nu_c = pl.current_body(eta, vc)
    d = np.array(p.d_lin[:3]) + np.array(p.d_quad[:3]) * np.abs(nu_c[:3])
    assert np.allclose(xdot[5:8], d * nu_c[:3] / p.mass_diag[:3], atol=1e-12)


def test_released_vehicle_drifts_with_the_current():
    p = pl.VehicleParams()
    vc = np.array([0.1, -0.2, 0.0])
    x = _run(np.zeros(10), np.zeros(5), vc, p, 60.0)
    ground_ned = pl.kinematics_j(x[:5])[:3, :3] @ x[5:8]
    assert np.allclose(ground_ned, vc, atol=1e-5)


def test_known_current_run_matches_analytic_steady_state():
    """Constant surge thrust T against a head current u_c: the water-relative speed
    solves X_u u_r + X_|u|u u_r^2 = T and the speed over ground is u_r + u_c."""
    p = pl.VehicleParams()
    thrust = 60.0
    u_c = -0.15  # current from ahead (heading north, current towards south)
    vc = np.array([u_c, 0.0, 0.0])
    x = _run(np.zeros(10), np.array([thrust, 0, 0, 0, 0]), vc, p, 80.0)
    a, b = p.d_quad[0], p.d_lin[0]
    u_r = (-b + math.sqrt(b * b + 4 * a * thrust)) / (2 * a)
    assert x[5] == pytest.approx(u_r + u_c, abs=1e-6)
    assert np.allclose(x[6:], 0.0, atol=1e-9)


def test_pitch_restoring_steady_state():
    p = pl.VehicleParams()
    moment = 10.0
    x = _run(np.zeros(10), np.array([0, 0, 0, moment, 0]), np.zeros(3), p, 80.0)
    assert x[3] == pytest.approx(math.asin(moment / p.w_gml), abs=1e-6)


def test_rk4_is_fourth_order():
    p = pl.VehicleParams()
    x0 = np.array([0, 0, 0, 0.1, 0.2, 0.8, 0.2, 0.1, 0.02, 0.05])
    tau = np.array([50.0, -20.0, 10.0, 2.0, 3.0])
    vc = np.array([0.1, 0.1, 0.0])
    ref = _run(x0, tau, vc, p, 5.0, dt=0.005)
    e1 = np.abs(_run(x0, tau, vc, p, 5.0, dt=0.1) - ref).max()
    e2 = np.abs(_run(x0, tau, vc, p, 5.0, dt=0.05) - ref).max()
    assert e2 < e1 / 10  # 16x in theory


def test_plant_model_matches_the_c_library():
    native = pytest.importorskip("auvmpc.native")
    ffi, lib = native.load("double")
    v = ffi.new("auvmpc_vehicle_t *")
    lib.auvmpc_vehicle_default(v)
    p = pl.VehicleParams()
    assert v.m == p.m and v.w_gml == pytest.approx(p.w_gml, rel=1e-12)
    rng = np.random.default_rng(7)
    c_out = ffi.new("auvmpc_real_t[25]")
    d_out = ffi.new("auvmpc_real_t[25]")
    for _ in range(5):
        nu = list(rng.normal(size=5))
        lib.auvmpc_model_c(v, nu, c_out)
        lib.auvmpc_model_d(v, nu, d_out)
        assert np.allclose(np.array(list(c_out)).reshape(5, 5), pl.coriolis_matrix(p, nu), atol=1e-12)
        assert np.allclose(np.array(list(d_out)).reshape(5, 5), pl.damping_matrix(p, nu), atol=1e-12)


def test_bad_parameters_are_rejected():
    with pytest.raises(ValueError, match="m, iy, iz"):
        pl.VehicleParams(m=-1.0)
    with pytest.raises(ValueError, match="added mass"):
        pl.VehicleParams(x_udot=30.0)
    with pytest.raises(ValueError, match="d_lin"):
        pl.VehicleParams(d_lin=(1.0, 2.0))
    with pytest.raises(ValueError, match="plant dt"):
        pl.Plant(dt=0.1)
