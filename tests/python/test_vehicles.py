"""Vehicle presets: one source for the plant, the thrusters and the controllers' model; the inner
model's zero pattern against the fast kernels' mask; the generic dense path; the plant of a preset
against an evaluation of its equations written here from docs/model.md (not from plant.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from auvmpc import plant as pl
from auvmpc import vehicles
from auvmpc.native import Controller, load, struct_to_dict
from auvmpc.thrusters import Thrusters

NAMES = vehicles.names()


def test_the_table_has_the_paper_first_and_the_bluerov2_heavy():
    assert NAMES[0] == "paper" and "bluerov2-heavy" in NAMES
    with pytest.raises(ValueError, match="expected one of paper, bluerov2-heavy"):
        vehicles.preset("nautilus")


@pytest.mark.parametrize("precision", ["double", "float"])
def test_plant_and_controller_take_the_same_vehicle(precision):
    """The plant's defaults are the C library's default vehicle, and for every preset the plant's
    parameters equal the controller's model (within the precision's rounding of the same literal)."""
    ffi, lib = load(precision)
    v = ffi.new("auvmpc_vehicle_t *")
    lib.auvmpc_vehicle_default(v)
    rtol = 1e-7 if precision == "float" else 0.0
    default = struct_to_dict(ffi, v)
    for k, val in pl.VehicleParams().as_dict().items():
        assert np.allclose(default[k], val, rtol=rtol, atol=0), k
    for name in NAMES:
        plant = pl.VehicleParams.from_preset(name).as_dict()
        ctl = Controller(precision, vehicle=vehicles.preset(name).model)
        model = struct_to_dict(ffi, ctl.cdata.vehicle)
        row = struct_to_dict(ffi, lib.auvmpc_vehicle_preset(lib.auvmpc_vehicle_preset_find(name.encode())).model)
        for k, val in plant.items():
            assert np.allclose(model[k], val, rtol=rtol, atol=0), (name, k)
            assert np.allclose(row[k], val, rtol=rtol, atol=0), (name, k)


@pytest.mark.parametrize("name", NAMES)
def test_thrusters_take_the_presets_layout(name):
    """B of the allocator (the firmware's and the plant's side alike) is the preset's layout:
    column i = [d, (r x d)_y, (r x d)_z], formed here from the preset's positions and directions."""
    pr = vehicles.preset(name)
    thr = Thrusters("double", 0.0, vehicle=name)
    r, d = pr.positions, pr.directions
    cross = np.cross(r, d)
    b = np.vstack([d.T, cross[:, 1], cross[:, 2]])
    assert np.allclose(thr.B, b, atol=1e-15)
    assert thr.thrust_fwd_max == pr.curve["thrust_fwd_max"]
    assert thr.deadband == pr.curve["deadband"]


def _mask(lib, which: str) -> np.ndarray:
    arr = getattr(lib, f"auvmpc_inner_mask_{which}")
    return np.array([int(arr[i]) for i in range(25)], dtype=bool).reshape(5, 5)


def _model(ffi, lib, vehicle: dict, nu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    v = ffi.new("auvmpc_vehicle_t *")
    lib.auvmpc_vehicle_default(v)
    for k, val in vehicle.items():
        if isinstance(val, list):
            for i, x in enumerate(val):
                getattr(v, k)[i] = x
        else:
            setattr(v, k, val)
    out = []
    for fn, args in (("auvmpc_model_m", ()), ("auvmpc_model_c", (list(nu),)), ("auvmpc_model_d", (list(nu),))):
        buf = ffi.new("auvmpc_real_t[25]")
        getattr(lib, fn)(v, *args, buf)
        out.append(np.array(list(buf)).reshape(5, 5))
    return out[0], out[1], out[2]


def _euler_tustin(m, c, d, ts):
    k = np.linalg.solve(m, c + d)
    eye = np.eye(5)
    a_e, b_e = eye - ts * k, ts * np.linalg.inv(m)
    p = eye + ts / 2 * k
    a_t, b_t = np.linalg.solve(p, eye - ts / 2 * k), np.linalg.solve(p, ts * np.linalg.inv(m))
    return a_e, b_e, a_t, b_t


@pytest.mark.parametrize("name", NAMES)
def test_zero_pattern_of_the_model_is_the_kernels_mask(name):
    """A = I - Ts M^-1 (C + D) and B = Ts M^-1 (Euler; Tustin's numerator and B's numerator have
    the same pattern), from the model's functions at random velocities: every nonzero lies inside
    the mask the written-out kernels assume, and every entry of A's mask is reached."""
    ffi, lib = load("double")
    mask_a, mask_b = _mask(lib, "a"), _mask(lib, "b")
    rng = np.random.default_rng(21)
    seen = np.zeros((5, 5), dtype=bool)
    model = vehicles.preset(name).model
    for _ in range(20):
        nu = rng.normal(size=5)
        m, c, d = _model(ffi, lib, model, nu)
        a_e, b_e, _, _ = _euler_tustin(m, c, d, 0.1)
        assert not np.any((a_e != 0) & ~mask_a), (name, a_e)
        assert not np.any((b_e != 0) & ~mask_b), (name, b_e)
        seen |= a_e != 0
    assert np.array_equal(seen, mask_a) or name != "paper"
    assert lib.auvmpc_vehicle_fits_kernels(ffi.new("auvmpc_vehicle_t *", _vehicle_struct(ffi, lib, model)[0]))
    assert Controller("double", vehicle=model).cdata.cache.inner_generic == 0


def _vehicle_struct(ffi, lib, values: dict):
    v = ffi.new("auvmpc_vehicle_t *")
    lib.auvmpc_vehicle_default(v)
    for k, val in values.items():
        if isinstance(val, list):
            for i, x in enumerate(val):
                getattr(v, k)[i] = x
        else:
            setattr(v, k, val)
    return v


def test_a_vehicle_outside_the_mask_takes_the_generic_path():
    """A centre of gravity below the origin couples surge with pitch in M (B is no longer diagonal)
    and sway with pitch rate in C: the controller must select the generic path."""
    ffi, lib = load("double")
    veh = {"zg": 0.05}
    m, c, d = _model(ffi, lib, veh, [0.5, 0.2, -0.1, 0.05, 0.1])
    a_e, b_e, _, _ = _euler_tustin(m, c, d, 0.1)
    assert np.any((b_e != 0) & ~_mask(lib, "b")) and np.any((a_e != 0) & ~_mask(lib, "a"))
    assert not lib.auvmpc_vehicle_fits_kernels(_vehicle_struct(ffi, lib, veh))
    ctl = Controller("double", vehicle=veh)
    assert ctl.cdata.cache.inner_generic == 1
    minv = np.array(list(ctl.cdata.cache.minv_full)).reshape(5, 5)
    assert np.allclose(minv, np.linalg.inv(m), rtol=1e-12, atol=1e-15)


def _fly(ctl: Controller, steps: int = 25) -> np.ndarray:
    """A short tracking run of the controller against a crude integrator of its own plan."""
    eta = np.array([0.3, -0.2, 0.4, 0.05, 0.2])
    nu = np.array([0.2, 0.1, -0.05, 0.0, 0.02])
    taus = []
    for k in range(steps):
        ref = np.tile([0.1 * k, 0.05 * k, 0.0, 0.0, 0.1], (ctl.np_outer, 1))
        out = ctl.step(eta, nu, ref, [0.1, 0.05, 0.0])
        tau = np.asarray(out["tau"] if isinstance(out, dict) else out.tau, dtype=float)
        taus.append(tau)
        nu = 0.9 * nu + 0.001 * tau
        eta = eta + 0.1 * nu
    return np.array(taus)


@pytest.mark.parametrize("disc", ["tustin", "euler"])
def test_generic_path_gives_the_fast_kernels_answer(disc):
    """On a vehicle inside the mask the generic dense path and the written-out kernels compute the
    same model: the controllers' tau agree to rounding over a run."""
    _, lib = load("double")
    names = {int(getattr(lib, n)): n for n in ("AUVMPC_DISC_EULER", "AUVMPC_DISC_TUSTIN")}
    settings = {"inner_disc": next(k for k, n in names.items() if n.endswith(disc.upper()))}
    fast = Controller("double", settings=settings, vehicle=vehicles.preset("paper").model)
    generic = Controller("double", settings=settings, vehicle=vehicles.preset("paper").model)
    generic.cdata.cache.inner_generic = 1
    t_fast, t_gen = _fly(fast), _fly(generic)
    assert np.max(np.abs(t_fast)) > 1.0
    assert np.allclose(t_fast, t_gen, rtol=1e-7, atol=1e-6), np.max(np.abs(t_fast - t_gen))


# ------------------------------------------------ the plant against its equations (docs/model.md)

def _independent_xdot(par: dict, state, tau, vc):
    """x_dot of the 5-DOF model written from the equations: eta_dot = J(eta) nu;
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau with M = M_RB + M_A,
    M_RB = diag(m, m, m, Iy, Iz) + m zg (e_u e_q' + e_q e_u'), C_RB from Fossen's rigid-body
    equations with roll rate 0 and r_g = [0, 0, zg], C_A from the added masses; the current's
    body-frame rate by a central difference along eta_dot."""
    eta, nu = np.asarray(state[:5], float), np.asarray(state[5:], float)
    th, ps = eta[3], eta[4]
    rz = np.array([[math.cos(ps), -math.sin(ps), 0], [math.sin(ps), math.cos(ps), 0], [0, 0, 1]])
    ry = np.array([[math.cos(th), 0, math.sin(th)], [0, 1, 0], [-math.sin(th), 0, math.cos(th)]])
    j1 = rz @ ry

    def nu_c(e):
        r = np.array([[math.cos(e[4]), -math.sin(e[4]), 0], [math.sin(e[4]), math.cos(e[4]), 0], [0, 0, 1]]) @ \
            np.array([[math.cos(e[3]), 0, math.sin(e[3])], [0, 1, 0], [-math.sin(e[3]), 0, math.cos(e[3])]])
        return np.concatenate([r.T @ vc, [0.0, 0.0]])

    eta_dot = np.concatenate([j1 @ nu[:3], [nu[3], nu[4] / math.cos(th)]])
    nur = nu - nu_c(eta)
    u, v, w, q, r = nur
    m, zg = par["m"], par["zg"]
    ma = -np.array([par["x_udot"], par["y_vdot"], par["z_wdot"], par["m_qdot"], par["n_rdot"]])
    mrb = np.diag([m, m, m, par["iy"], par["iz"]])
    mrb[0, 3] = mrb[3, 0] = m * zg
    mm = mrb + np.diag(ma)
    # rigid body forces (Fossen 2011, eq. 3.47 with p = 0, x_g = y_g = 0): X: m(-v r + w q),
    # Y: m(u r + zg q r), Z: m(-u q - zg q^2), M: m zg (w q - v r), N: 0
    f_rb = np.array([m * (-v * r + w * q), m * (u * r + zg * q * r), m * (-u * q - zg * q * q),
                     m * zg * (w * q - v * r), 0.0])
    # added-mass Coriolis (Fossen 2011, eq. 6.45 restricted to 5 DOF): -S(A11 nu1) nu2 and
    # -S(A11 nu1) nu1 - S(A22 nu2) nu2 with A11 = diag(Xa, Ya, Za), A22 = diag(Ka, Ma, Na)
    a1 = ma[:3] * np.array([u, v, w])
    a2 = np.array([0.0, ma[3] * q, ma[4] * r])
    nu2 = np.array([0.0, q, r])
    lin = np.cross(nu2, a1)
    ang = np.cross(np.array([u, v, w]), a1) + np.cross(nu2, a2)
    f_a = np.array([lin[0], lin[1], lin[2], ang[1], ang[2]])
    damp = (np.asarray(par["d_lin"]) + np.asarray(par["d_quad"]) * np.abs(nur)) * nur
    g = np.array([0, 0, 0, par["w_gml"] * math.sin(th), 0])
    nur_dot = np.linalg.solve(mm, np.asarray(tau) - f_rb - f_a - damp - g)
    h = 1e-6
    ncd = (nu_c(eta + h * eta_dot) - nu_c(eta - h * eta_dot)) / (2 * h)
    return np.concatenate([eta_dot, nur_dot + ncd])


@pytest.mark.parametrize("name,zg", [("paper", 0.0), ("bluerov2-heavy", 0.0), ("bluerov2-heavy", 0.01)])
def test_preset_plant_against_its_equations(name, zg):
    par = pl.VehicleParams.from_preset(name, {"zg": zg})
    rng = np.random.default_rng(7)
    scale = 50.0 if name == "paper" else 5.0
    for _ in range(15):
        state = np.concatenate([rng.normal(size=3), rng.uniform(-0.5, 0.5, 2), rng.normal(size=5) * 0.4])
        tau = rng.normal(size=5) * scale
        vc = rng.normal(size=3) * 0.2
        got = pl.dynamics(state, tau, vc, par)
        want = _independent_xdot(par.as_dict(), state, tau, vc)
        assert np.allclose(got, want, rtol=1e-6, atol=1e-6), (got - want)
