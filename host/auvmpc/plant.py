"""The 5-DOF AUV plant of docs/model.md (paper section 2, typos corrected).

State ``x = [eta, nu]`` with ``eta = [x y z theta psi]`` (NED, z down) and
``nu = [u v w q r]`` (body frame, velocity over ground). Roll is neglected.

The hydrodynamics act on the water-relative velocity ``nu_r = nu - nu_c``,
``nu_c = [J1(eta)^T v_c, 0, 0]`` for a current ``v_c`` given in NED (Fossen 2011,
eq. 10.1 with an irrotational current):

    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
    eta_dot    = J(eta) nu

For a current that is constant in NED over an integration step,
``nu_dot = nu_r_dot + d/dt(J1^T) v_c`` (the body-frame current turns with the
vehicle). A current that jumps between steps (the paper's held random
disturbance) changes ``nu_r`` at once and ``nu`` not at all: the vehicle's
momentum over ground is continuous and the water acceleration itself exerts no
force (the Froude-Krylov term is neglected, as in Fossen's simulators).

The plant's parameters (:class:`VehicleParams`) are separate from the
controller's model, so a scenario can give the plant a different mass, added
mass or damping (model mismatch).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from . import vehicles

NDOF = 5
#: Gravity used for the documented restoring moment W * GM_L.
GRAVITY = 9.81
#: Longitudinal metacentric height GM_L (m): not in the paper; chosen so that the
#: restoring moment at the spiral's 0.165 rad pitch (about 6 N m) is well inside
#: the 50 N m pitch moment limit. W * GM_L = 185 * 9.81 * 0.02 = 36.297 N m.
GM_L = 0.02


_PAPER = vehicles.preset(vehicles.DEFAULT).model


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle parameters in SI units; names as ``auvmpc_vehicle_t``. The defaults are the
    "paper" preset of the C table (paper Table 1), read through the binding (auvmpc.vehicles)."""

    m: float = _PAPER["m"]
    iy: float = _PAPER["iy"]
    iz: float = _PAPER["iz"]
    x_udot: float = _PAPER["x_udot"]
    y_vdot: float = _PAPER["y_vdot"]
    z_wdot: float = _PAPER["z_wdot"]
    m_qdot: float = _PAPER["m_qdot"]
    n_rdot: float = _PAPER["n_rdot"]
    d_lin: tuple[float, ...] = tuple(_PAPER["d_lin"])
    d_quad: tuple[float, ...] = tuple(_PAPER["d_quad"])
    w_gml: float = _PAPER["w_gml"]
    zg: float = _PAPER["zg"]

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            vals = v if isinstance(v, tuple) else (v,)
            if isinstance(v, tuple) and len(v) != NDOF:
                raise ValueError(f"{f.name}: expected {NDOF} numbers, got {len(v)}")
            for x in vals:
                if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
                    raise ValueError(f"{f.name}: expected finite numbers, got {v!r}")
        if self.m <= 0 or self.iy <= 0 or self.iz <= 0:
            raise ValueError("m, iy, iz: expected > 0")
        if max(self.x_udot, self.y_vdot, self.z_wdot, self.m_qdot, self.n_rdot) > 0:
            raise ValueError("added masses x_udot .. n_rdot: expected <= 0 (Fossen's sign convention)")
        if min(self.d_lin) < 0 or min(self.d_quad) < 0 or self.w_gml < 0:
            raise ValueError("d_lin, d_quad, w_gml: expected >= 0")
        if not (self.m * self.zg) ** 2 < (self.m - self.x_udot) * (self.iy - self.m_qdot):
            raise ValueError("zg: expected |m zg| small enough for a positive definite M")

    @classmethod
    def from_preset(cls, name: str, overrides: Mapping[str, Any] | None = None) -> VehicleParams:
        """The preset's parameters (auvmpc.vehicles) with some fields replaced."""
        base = {k: v for k, v in vehicles.preset(name).model.items() if k in cls.__dataclass_fields__}
        return replace(cls(), **_as_fields({**base, **dict(overrides or {})}))

    @classmethod
    def from_overrides(cls, overrides: Mapping[str, Any] | None) -> VehicleParams:
        """Default parameters with some fields replaced (lists become tuples)."""
        if not overrides:
            return cls()
        return replace(cls(), **_as_fields(overrides))

    def as_dict(self) -> dict[str, Any]:
        """Fields as a dict of floats and lists (the binding's ``vehicle=`` format)."""
        return {
            f.name: (
                list(getattr(self, f.name))
                if isinstance(getattr(self, f.name), tuple)
                else float(getattr(self, f.name))
            )
            for f in fields(self)
        }

    @property
    def mass_diag(self) -> np.ndarray:
        """Diagonal of M = M_RB + M_A."""
        return np.array(
            [
                self.m - self.x_udot,
                self.m - self.y_vdot,
                self.m - self.z_wdot,
                self.iy - self.m_qdot,
                self.iz - self.n_rdot,
            ]
        )


def _as_fields(values: Mapping[str, Any]) -> dict[str, Any]:
    return {k: (tuple(float(x) for x in v) if isinstance(v, (list, tuple)) else v) for k, v in values.items()}


def kinematics_j(eta) -> np.ndarray:
    """J(eta) = blockdiag(J1, J2) (5x5): eta_dot = J nu (docs/model.md, paper eq. 3 corrected)."""
    th, ps = float(eta[3]), float(eta[4])
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    j = np.zeros((NDOF, NDOF))
    j[:3, :3] = [[cp * ct, -sp, cp * st], [sp * ct, cp, sp * st], [-st, 0.0, ct]]
    j[3, 3] = 1.0
    j[4, 4] = 1.0 / ct
    return j


def mass_matrix(p: VehicleParams) -> np.ndarray:
    """M = M_RB + M_A (paper eq. 5): diagonal, with M_03 = M_30 = m zg for a CG below the origin."""
    mm = np.diag(p.mass_diag)
    if p.zg != 0.0:
        mm[0, 3] = mm[3, 0] = p.m * p.zg
    return mm


def coriolis_matrix(p: VehicleParams, nu) -> np.ndarray:
    """C(nu) = C_RB(nu) + C_A(nu), paper eqs. (6), (7) (skew-symmetric)."""
    u, v, w = float(nu[0]), float(nu[1]), float(nu[2])
    m, xu, yv, zw = p.m, p.x_udot, p.y_vdot, p.z_wdot
    c_rb = np.array(
        [
            [0, 0, 0, m * w, -m * v],
            [0, 0, 0, 0, m * u],
            [0, 0, 0, -m * u, 0],
            [-m * w, 0, m * u, 0, 0],
            [m * v, -m * u, 0, 0, 0],
        ],
        dtype=float,
    )
    c_a = np.array(
        [
            [0, 0, 0, -zw * w, yv * v],
            [0, 0, 0, 0, -xu * u],
            [0, 0, 0, xu * u, 0],
            [zw * w, 0, -xu * u, 0, 0],
            [-yv * v, xu * u, 0, 0, 0],
        ],
        dtype=float,
    )
    if p.zg != 0.0:
        # a CG zg below the origin (roll rate zero): m zg q r in sway, -m zg q^2 in heave,
        # m zg (w q - v r) in pitch, skew-symmetric
        q, r = float(nu[3]), float(nu[4])
        mz = m * p.zg
        c_rb[1, 3] += mz * r
        c_rb[3, 1] -= mz * r
        c_rb[2, 3] -= mz * q
        c_rb[3, 2] += mz * q
    return c_rb + c_a


def damping_matrix(p: VehicleParams, nu) -> np.ndarray:
    """D(nu) = diag(d_lin) + diag(d_quad |nu|), positive (docs/model.md)."""
    return np.diag(np.asarray(p.d_lin) + np.asarray(p.d_quad) * np.abs(np.asarray(nu, dtype=float)))


def restoring(p: VehicleParams, eta) -> np.ndarray:
    """g(eta) = [0 0 0 W GM_L sin(theta) 0]."""
    return np.array([0.0, 0.0, 0.0, p.w_gml * math.sin(float(eta[3])), 0.0])


def current_body(eta, v_c_ned) -> np.ndarray:
    """nu_c = [J1(eta)^T v_c; 0; 0] for a current v_c in NED."""
    th, ps = float(eta[3]), float(eta[4])
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    vx, vy, vz = (float(x) for x in v_c_ned)
    a = cp * vx + sp * vy
    b = -sp * vx + cp * vy
    return np.array([ct * a - st * vz, b, st * a + ct * vz, 0.0, 0.0])


def dynamics(state, tau, v_c_ned, p: VehicleParams) -> np.ndarray:
    """Time derivative of the state ``[eta, nu]`` under ``tau`` and NED current ``v_c_ned``.

    Implements M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,
    eta_dot = J(eta) nu, nu = nu_r + nu_c (module docstring). Pure: no state.
    Written out in scalars because it is called four times per RK4 step.
    """
    _x, _y, _z, th, ps, u, v, w, q, r = (float(s) for s in state)
    t_u, t_v, t_w, t_q, t_r = (float(s) for s in tau)
    vx, vy, vz = (float(s) for s in v_c_ned)
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    # kinematics on the ground velocity
    x_dot = cp * ct * u - sp * v + cp * st * w
    y_dot = sp * ct * u + cp * v + sp * st * w
    z_dot = -st * u + ct * w
    th_dot = q
    ps_dot = r / ct
    # body-frame current and its rate while the body turns in a fixed NED current
    a = cp * vx + sp * vy
    b = -sp * vx + cp * vy
    uc, vc, wc = ct * a - st * vz, b, st * a + ct * vz
    uc_dot = -st * th_dot * a + ct * b * ps_dot - ct * th_dot * vz
    vc_dot = -a * ps_dot
    wc_dot = ct * th_dot * a + st * b * ps_dot - st * th_dot * vz
    ur, vr, wr, qr, rr = u - uc, v - vc, w - wc, q, r
    m, xu, yv, zw = p.m, p.x_udot, p.y_vdot, p.z_wdot
    # C(nu_r) nu_r, eqs. (6)+(7) multiplied out
    c1 = (m - zw) * wr * qr - (m - yv) * vr * rr
    c2 = (m - xu) * ur * rr
    c3 = -(m - xu) * ur * qr
    c4 = (zw - xu) * ur * wr
    c5 = (xu - yv) * ur * vr
    dl, dq = p.d_lin, p.d_quad
    d1 = (dl[0] + dq[0] * abs(ur)) * ur
    d2 = (dl[1] + dq[1] * abs(vr)) * vr
    d3 = (dl[2] + dq[2] * abs(wr)) * wr
    d4 = (dl[3] + dq[3] * abs(qr)) * qr
    d5 = (dl[4] + dq[4] * abs(rr)) * rr
    g4 = p.w_gml * st
    mu, mv, mw = m - xu, m - yv, m - zw
    mq, mr = p.iy - p.m_qdot, p.iz - p.n_rdot
    if p.zg != 0.0:
        # CG zg below the origin: C_RB's terms and the surge-pitch block of M
        mz = m * p.zg
        c2 += mz * qr * rr
        c3 -= mz * qr * qr
        c4 += mz * (wr * qr - vr * rr)
        fu, fq = t_u - c1 - d1, t_q - c4 - d4 - g4
        det = mu * mq - mz * mz
        udot, qdot = (mq * fu - mz * fq) / det, (mu * fq - mz * fu) / det
    else:
        udot, qdot = (t_u - c1 - d1) / mu, (t_q - c4 - d4 - g4) / mq
    return np.array(
        [
            x_dot,
            y_dot,
            z_dot,
            th_dot,
            ps_dot,
            udot + uc_dot,
            (t_v - c2 - d2) / mv + vc_dot,
            (t_w - c3 - d3) / mw + wc_dot,
            qdot,
            (t_r - c5 - d5) / mr,
        ]
    )


def rk4_step(state: np.ndarray, tau, v_c_ned, p: VehicleParams, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of :func:`dynamics`, tau and current held."""
    k1 = dynamics(state, tau, v_c_ned, p)
    k2 = dynamics(state + 0.5 * dt * k1, tau, v_c_ned, p)
    k3 = dynamics(state + 0.5 * dt * k2, tau, v_c_ned, p)
    k4 = dynamics(state + dt * k3, tau, v_c_ned, p)
    return state + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def kinetic_energy(p: VehicleParams, nu_r) -> float:
    """1/2 nu_r' M nu_r: kinetic energy of the vehicle and its added mass relative to the water."""
    nu_r = np.asarray(nu_r, dtype=float)
    return 0.5 * float(nu_r @ (mass_matrix(p) @ nu_r))


def potential_energy(p: VehicleParams, eta) -> float:
    """W GM_L (1 - cos theta): the potential of the pitch restoring moment."""
    return p.w_gml * (1.0 - math.cos(float(eta[3])))


@dataclass
class Plant:
    """The plant: parameters, integration step and state, stepped with RK4."""

    params: VehicleParams = field(default_factory=VehicleParams)
    dt: float = 0.05
    state: np.ndarray = field(default_factory=lambda: np.zeros(2 * NDOF))
    surface: bool = False  # a water surface at z = 0: no motion above it (the SITL's)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.dt) and 0 < self.dt <= 0.05):
            raise ValueError(f"plant dt: expected 0 < dt <= 0.05 s, got {self.dt!r}")
        self.state = np.asarray(self.state, dtype=float).copy()
        if self.state.shape != (2 * NDOF,):
            raise ValueError(f"plant state: expected {2 * NDOF} numbers, got shape {self.state.shape}")

    @property
    def eta(self) -> np.ndarray:
        return self.state[:NDOF]

    @property
    def nu(self) -> np.ndarray:
        return self.state[NDOF:]

    def step(self, tau, v_c_ned) -> None:
        """Advance by dt with tau and the current held."""
        self.state = rk4_step(self.state, tau, v_c_ned, self.params, self.dt)
        if self.surface and self.state[2] < 0.0:  # at the surface: z = 0, no upward NED velocity
            th = self.state[3]
            self.state[2] = 0.0
            if -math.sin(th) * self.state[5] + math.cos(th) * self.state[7] < 0.0:
                self.state[7] = math.tan(th) * self.state[5]


# ----------------------------------------------------------------------------- 6 DOF
#
# The 6-DOF plant of the presets that simulate roll (``six_dof`` in the C table; docs/vehicles.md).
# State ``[x y z phi theta psi u v w p q r]``; the same current model as above, in matrix form:
#
#     M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,   eta_dot = J(eta) nu
#
# M = M_RB + M_A (6 x 6: diag(m, m, m, ix, iy, iz) with the CG offset zg's m S(r_g) blocks, minus
# the diagonal added mass), C from M by Kirchhoff's form (Fossen 2011, theorem 3.2: the rigid-body
# and the added-mass Coriolis terms at once), D diagonal linear plus quadratic, and the restoring
# couple of Fossen's eq. 4.6 for W = B with the centres on the z axis:
# g = [0, 0, 0, W GM_T cos(theta) sin(phi), W GM_L sin(theta), 0]. The body-frame current turns
# with the body: d/dt (R^T v_c) = -omega x (R^T v_c). tau's roll moment K comes from the thrusters
# (their thrusts when they are in the loop; otherwise the allocation's pseudo-inverse of tau).

NDOF6 = 6


@dataclass(frozen=True)
class RollParams:
    """The roll terms of a preset (``auvmpc_vehicle_roll_t``)."""

    ix: float
    k_pdot: float
    k_p: float
    k_pp: float
    w_gmt: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"roll.{f.name}: expected a finite number, got {v!r}")
        if self.ix <= 0 or self.k_pdot > 0 or min(self.k_p, self.k_pp, self.w_gmt) < 0:
            raise ValueError("roll: expected ix > 0, k_pdot <= 0, k_p, k_pp, w_gmt >= 0")


def _skew(a) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def mass_matrix6(p: VehicleParams, roll: RollParams) -> np.ndarray:
    """M = M_RB + M_A (6 x 6), the CG at (0, 0, zg), inertia diag(ix, iy, iz) about the origin."""
    mm = np.zeros((NDOF6, NDOF6))
    mm[:3, :3] = np.eye(3) * p.m
    mm[3:, 3:] = np.diag([roll.ix, p.iy, p.iz])
    srg = _skew([0.0, 0.0, p.zg]) * p.m
    mm[:3, 3:] = -srg
    mm[3:, :3] = srg
    return mm - np.diag([p.x_udot, p.y_vdot, p.z_wdot, roll.k_pdot, p.m_qdot, p.n_rdot])


def dynamics6(state, tau6, v_c_ned, p: VehicleParams, roll: RollParams, minv: np.ndarray | None = None,
              mm: np.ndarray | None = None) -> np.ndarray:
    """Time derivative of the 12-state ``[eta, nu]`` under ``tau6 = [X Y Z K M N]`` (pure)."""
    s = np.asarray(state, dtype=float)
    phi, th, ps = s[3], s[4], s[5]
    nu = s[6:]
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    rot = np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )
    tt = np.array([[1.0, sf * st / ct, cf * st / ct], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])
    if mm is None:
        mm = mass_matrix6(p, roll)
    if minv is None:
        minv = np.linalg.inv(mm)
    nc1 = rot.T @ np.asarray(v_c_ned, dtype=float)
    omega = nu[3:]
    nu_r = nu.copy()
    nu_r[:3] -= nc1
    h = mm @ nu_r  # momenta: C(nu_r) nu_r = [omega x h1; v x h1 + omega x h2] (Kirchhoff)
    cnu = np.concatenate([np.cross(nu_r[3:], h[:3]), np.cross(nu_r[:3], h[:3]) + np.cross(nu_r[3:], h[3:])])
    dl = np.array([p.d_lin[0], p.d_lin[1], p.d_lin[2], roll.k_p, p.d_lin[3], p.d_lin[4]])
    dq = np.array([p.d_quad[0], p.d_quad[1], p.d_quad[2], roll.k_pp, p.d_quad[3], p.d_quad[4]])
    dnu = (dl + dq * np.abs(nu_r)) * nu_r
    g = np.array([0.0, 0.0, 0.0, roll.w_gmt * ct * sf, p.w_gml * st, 0.0])
    nu_r_dot = minv @ (np.asarray(tau6, dtype=float) - cnu - dnu - g)
    nu_dot = nu_r_dot.copy()
    nu_dot[:3] -= np.cross(omega, nc1)
    return np.concatenate([rot @ nu[:3], tt @ omega, nu_dot])


def roll_row(positions, directions) -> np.ndarray:
    """Each thruster's roll moment per newton: (r x d)_x = y d_z - z d_y."""
    r, d = np.asarray(positions, dtype=float), np.asarray(directions, dtype=float)
    return r[:, 1] * d[:, 2] - r[:, 2] * d[:, 1]


def _five_of(full: np.ndarray) -> np.ndarray:
    return full[[0, 1, 2, 4, 5, 6, 7, 8, 10, 11]]


class Plant6:
    """The 6-DOF plant with the interface of :class:`Plant`: ``state``, ``eta`` and ``nu`` are the
    5-DOF components (what the navigation and the logs see); ``full`` is the 12-state, ``phi_log``
    the roll angle after each step and ``k_log`` the roll moment that drove it."""

    def __init__(self, params: VehicleParams, roll: RollParams, k_of_thrust, k_of_tau, dt: float = 0.05,
                 state=None, surface: bool = False, thrusters: Any = None,
                 roll_gains: tuple[float, float, float] | None = None):
        if not (math.isfinite(dt) and 0 < dt <= 0.05):
            raise ValueError(f"plant dt: expected 0 < dt <= 0.05 s, got {dt!r}")
        self.params, self.roll, self.dt, self.surface, self.thrusters = params, roll, float(dt), surface, thrusters
        self.k_of_thrust = np.asarray(k_of_thrust, dtype=float)  # 8: K per newton of each thruster
        self.k_of_tau = np.asarray(k_of_tau, dtype=float)  # 5: K of the allocation's thrusts for tau
        s5 = np.zeros(2 * NDOF) if state is None else np.asarray(state, dtype=float)
        if s5.shape != (2 * NDOF,):
            raise ValueError(f"plant state: expected {2 * NDOF} numbers, got shape {s5.shape}")
        self.full = np.zeros(2 * NDOF6)
        self.full[[0, 1, 2, 4, 5, 6, 7, 8, 10, 11]] = s5
        self._mm = mass_matrix6(params, roll)
        self._minv = np.linalg.inv(self._mm)
        self.phi_log: list[float] = []
        self.k_log: list[float] = []
        # the allocation's roll row without thrusters in the loop: the stabiliser's K (kp, kd, k_max),
        # latched at each control step (latch_roll), is what the thrusters make in roll
        self.roll_gains = roll_gains
        self.k_hold: float | None = None

    def roll_measured(self) -> tuple[float, float]:
        """(roll, roll rate): what the vehicle's navigation gives the roll row."""
        return float(self.full[3]), float(self.full[9])

    def latch_roll(self, roll: tuple[float, float]) -> None:
        """A control step's roll demand K = clamp(-kp phi - kd p) (roll_alloc.h), held until the next."""
        if self.roll_gains is not None:
            kp, kd, kmax = self.roll_gains
            self.k_hold = float(np.clip(-kp * roll[0] - kd * roll[1], -kmax, kmax))

    @property
    def state(self) -> np.ndarray:
        return _five_of(self.full)

    @property
    def eta(self) -> np.ndarray:
        return self.state[:NDOF]

    @property
    def nu(self) -> np.ndarray:
        return self.state[NDOF:]

    def roll_moment(self, tau) -> float:
        """K: the thrusters' (after their step) when they are in the loop, else the allocation's."""
        if self.thrusters is not None:
            return float(self.k_of_thrust @ np.asarray(self.thrusters.thrust, dtype=float))
        if self.k_hold is not None:
            return self.k_hold
        return float(self.k_of_tau @ np.asarray(tau, dtype=float))

    def step(self, tau, v_c_ned) -> None:
        """Advance by dt (RK4) with tau (5-DOF, its K added) and the current held."""
        t5 = np.asarray(tau, dtype=float)
        k = self.roll_moment(t5)
        tau6 = np.array([t5[0], t5[1], t5[2], k, t5[3], t5[4]])
        f = lambda s: dynamics6(s, tau6, v_c_ned, self.params, self.roll, self._minv, self._mm)
        s, dt = self.full, self.dt
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        self.full = s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if self.surface and self.full[2] < 0.0:  # at the surface: z = 0, no upward NED velocity
            self.full[2] = 0.0
            phi, th = self.full[3], self.full[4]
            zdot = np.array([-math.sin(th), math.cos(th) * math.sin(phi), math.cos(th) * math.cos(phi)])
            up = float(zdot @ self.full[6:9])
            if up < 0.0:
                self.full[6:9] -= up * zdot  # the NED-vertical part removed
        self.phi_log.append(float(self.full[3]))
        self.k_log.append(k)


def roll_gains_default() -> tuple[float, float, float]:
    """kp, kd, k_max of the roll row's stabiliser (roll_alloc.h's defaults, read through the binding)."""
    from .native import load

    ffi, lib = load("double")
    r = ffi.new("auvmpc_roll_alloc_t *")
    lib.auvmpc_roll_alloc_init(r)
    return float(r.kp), float(r.kd), float(r.k_max)


def make_plant(params: VehicleParams, dt: float, state, vehicle: str = vehicles.DEFAULT, thrusters: Any = None,
               dof: int | None = None, roll_hold: bool = True, **options: Any) -> Plant | Plant6:
    """The plant of a run: :class:`Plant6` for a preset that simulates roll (``dof`` 6 or 5 forces
    one), :class:`Plant` (unchanged, the paper's) otherwise. roll_hold: the allocation's roll row
    (roll_alloc.h) holds roll; False: the thrusters' roll moment is the 5-row allocation's."""
    pre = vehicles.preset(vehicle)
    six = pre.six_dof if dof is None else dof == 6
    if dof not in (None, 5, 6):
        raise ValueError(f"plant dof: expected 5 or 6, got {dof!r}")
    if not six:
        return Plant(params=params, dt=dt, state=state, **options)
    k_thr = roll_row(pre.positions, pre.directions)
    b = np.array(_alloc_rows(pre.positions, pre.directions))
    k_tau = k_thr @ np.linalg.pinv(b)
    gains = roll_gains_default() if roll_hold else None
    return Plant6(params, RollParams(**pre.roll), k_thr, k_tau, dt=dt, state=state, thrusters=thrusters,
                  roll_gains=gains, **options)


def _alloc_rows(positions, directions) -> np.ndarray:
    """The 5-DOF rows of the thrusters' map (X Y Z M N per newton): d and (r x d)_y, (r x d)_z."""
    r, d = np.asarray(positions, dtype=float), np.asarray(directions, dtype=float)
    m = np.cross(r, d)
    return np.vstack([d[:, 0], d[:, 1], d[:, 2], m[:, 1], m[:, 2]])
