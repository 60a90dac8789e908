"""The three controllers the simulator compares, behind one interface.

* ``dlmpc``: the double closed-loop MPC of the paper, the C core library in
  process through cffi (:class:`auvmpc.native.Controller`).
* ``mpc``: the "conventional MPC" baseline (docs/baselines.md): the same C outer
  (kinematic) MPC alone, tau by inverse dynamics on the controller's model,
  saturated to the tau limits.
* ``tsmc``: a nonsingular terminal sliding-mode tracking controller in eta
  coordinates with a boundary layer (docs/baselines.md), saturated likewise.

The baselines have no limit on the tau increment unless given one
(``tau_du_max``, :meth:`IncrementBound.set_increment_bound`: the designed MPC's
hard bound, so that all three drive the same actuator; docs/baselines.md).

Each controller runs once per sample period ``ts``; the simulator holds its tau
until the next sample. ``step`` returns a :class:`ControlOutput`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import plant as pl
from .trajectories import Trajectory, wrap_pi

NDOF = 5
CONTROLLERS = ("dlmpc", "mpc", "tsmc")

# TAU_MAX (the paper's tau amplitude limits, section 5, the same for every
# controller: the C library's default inner.u_max) and CURRENT_WINDOW_MAX
# (AUVMPC_MPC_CURRENT_WINDOW_MAX) are read from the C library on first use
# (module __getattr__ below), not copied.
_TAU_MAX: list[float] = []


def _tau_max() -> np.ndarray:
    if not _TAU_MAX:
        from .native import Controller

        _TAU_MAX.extend(float(v) for v in Controller.default_settings("double")["inner"]["u_max"])
    return np.array(_TAU_MAX)


def _current_window_max() -> int:
    from .native import build_info

    return build_info("double").current_window_max


def __getattr__(name: str) -> Any:
    if name == "TAU_MAX":
        return _tau_max()
    if name == "CURRENT_WINDOW_MAX":
        return _current_window_max()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass
class ControlOutput:
    """One sample's output: tau, the velocity command (None for tsmc), QP reports."""

    tau: np.ndarray
    nu_cmd: np.ndarray | None = None
    outer: Any = None
    inner: Any = None
    current: np.ndarray | None = None  # dlmpc: the NED current its inner loop used (told or estimated)


class ConfigError(ValueError):
    """A controller setting is wrong (the message names it)."""


def _vec5(name: str, value, positive: bool = True) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: expected a list of 5 numbers, got {value!r}") from None
    if arr.shape != (NDOF,) or not np.isfinite(arr).all() or (positive and (arr <= 0).any()):
        raise ConfigError(
            f"{name}: expected a list of 5 finite{' positive' if positive else ''} numbers, got {value!r}"
        )
    return arr


def _tau_limits(settings: Mapping[str, Any]) -> np.ndarray:
    inner = settings.get("inner", {}) if settings else {}
    return _vec5("inner.u_max", inner["u_max"]) if "u_max" in inner else _tau_max()


_HORIZON_DEFAULTS: dict[str, dict[str, tuple[int, int]]] = {}


def horizon_limits(precision: str = "double") -> tuple[int, int]:
    """``(AUVMPC_NP_MAX, AUVMPC_NC_MAX)`` of the C build, asked of the library (``auvmpc_build_info``)."""
    from .native import build_info, load

    if precision not in _HORIZON_DEFAULTS:
        ffi, lib = load(precision)
        s = ffi.new("auvmpc_settings_t *")
        lib.auvmpc_settings_default(s)
        _HORIZON_DEFAULTS[precision] = {"outer": (s.outer.np, s.outer.nc), "inner": (s.inner.np, s.inner.nc)}
    info = build_info(precision)
    return info.np_max, info.nc_max


def check_horizons(settings: Mapping[str, Any] | None, precision: str = "double") -> None:
    """Raise ConfigError naming the loop's ``np``/``nc``, its value and the allowed range.

    Only integer values are checked here (anything else is left to the
    binding, which names the key and the expected type)."""
    np_max, nc_max = horizon_limits(precision)
    for loop in ("outer", "inner"):
        table = (settings or {}).get(loop)
        if not isinstance(table, Mapping):
            continue
        np_ = table.get("np", _HORIZON_DEFAULTS[precision][loop][0])
        nc = table.get("nc", _HORIZON_DEFAULTS[precision][loop][1])
        is_int = [isinstance(v, int) and not isinstance(v, bool) for v in (np_, nc)]
        if is_int[0] and not 1 <= np_ <= np_max:
            raise ConfigError(
                f"{loop}.np = {np_!r}: expected an integer in 1..{np_max} (AUVMPC_NP_MAX, the library's "
                "compile-time maximum; auvmpc_settings_check returns AUVMPC_ERR_DIMENSION)"
            )
        if is_int[1]:
            top = min(np_, nc_max) if is_int[0] else nc_max
            if not 1 <= nc <= top:
                raise ConfigError(
                    f"{loop}.nc = {nc!r}: expected an integer in 1..{top} (at most np = {np_} and AUVMPC_NC_MAX "
                    f"= {nc_max}, the library's compile-time maximum; else AUVMPC_ERR_DIMENSION)"
                )


def check_current_forecast(settings: Mapping[str, Any] | None) -> None:
    """Raise ConfigError naming ``current_persistence`` or ``current_mean_window`` when out of range.

    Only numbers are checked here (anything else is left to the binding)."""
    s = settings or {}
    rho = s.get("current_persistence")
    if isinstance(rho, (int, float)) and not isinstance(rho, bool) and not 0.0 <= rho <= 1.0:
        raise ConfigError(
            f"current_persistence = {rho!r}: expected a number in [0, 1] (the correlation of the told "
            "current's deviation one sample apart; 1 holds it, \"auto\" takes it from the scenario)"
        )
    win = s.get("current_mean_window")
    win_max = _current_window_max()
    if isinstance(win, int) and not isinstance(win, bool) and not 1 <= win <= win_max:
        raise ConfigError(
            f"current_mean_window = {win!r}: expected an integer in 1..{win_max} "
            "(AUVMPC_MPC_CURRENT_WINDOW_MAX; samples in the running mean of the told current)"
        )



def native_controller(precision: str, settings: Mapping[str, Any] | None, vehicle: Mapping[str, Any] | None):
    """A :class:`auvmpc.native.Controller` (the C library) with settings and vehicle overrides.

    Raises ConfigError for a horizon outside the library's range (naming it)."""
    from .native import Controller  # built by `make native`

    check_horizons(settings, precision)
    check_current_forecast(settings)
    return Controller(precision=precision, settings=dict(settings or {}), vehicle=dict(vehicle or {}))


class IncrementBound:
    """An optional bound on a baseline's tau increment per sample, |tau(k) - tau(k-1)| <= du.

    None (the default): no bound, as in the paper's baselines. With a bound the
    controller's own tau is moved towards by at most ``du`` per axis from the
    tau it held, starting from tau(-1) = 0 as the designed MPC does (its
    ``tau_prev`` after a reset), and then kept within the amplitude limits."""

    name = "baseline"
    tau_max: np.ndarray

    tau_du_max: np.ndarray | None = None
    _tau_held: np.ndarray | None = None

    def set_increment_bound(self, du_max) -> None:
        """Bound the increment per sample to ``du_max`` (5 positive numbers), or None for none."""
        self.tau_du_max = None if du_max is None else _vec5(f"{self.name}.tau_du_max", du_max)
        self._tau_held = None

    def _bounded(self, tau: np.ndarray) -> np.ndarray:
        if self.tau_du_max is None:
            return tau
        held = np.zeros(NDOF) if self._tau_held is None else self._tau_held
        # the amplitude limits still win (they shrink when a thruster fails)
        tau = np.clip(held + np.clip(tau - held, -self.tau_du_max, self.tau_du_max), -self.tau_max, self.tau_max)
        self._tau_held = tau
        return tau


class DoubleLoopMPC:
    """The paper's double closed-loop MPC (C library)."""

    name = "dlmpc"

    def __init__(
        self,
        settings: Mapping[str, Any] | None = None,
        vehicle: Mapping[str, Any] | None = None,
        precision: str = "double",
    ):
        self.ctl = native_controller(precision, settings, vehicle)
        s = self.ctl.settings
        self.ts = float(s["ts"])
        self.np = int(s["outer"]["np"])
        self.tau_max = np.asarray(s["inner"]["u_max"], dtype=float)

    def reset(self) -> None:
        self.ctl.reset()

    def step(self, t: float, eta, nu, traj: Trajectory, current_ned) -> ControlOutput:
        ref = traj.horizon(t, self.ts, self.np, float(eta[4]))
        r = self.ctl.step(eta, nu, ref, current_ned)
        return ControlOutput(tau=r.tau, nu_cmd=r.nu_cmd, outer=r.outer, inner=r.inner, current=self.ctl.current())


class ConventionalMPC(IncrementBound):
    """Outer kinematic MPC (C) + inverse dynamics (docs/baselines.md, Zhang et al. 2019):

    tau = M (nu_d - nu)/Ts + C(nu) nu + D(nu) nu + g(eta), saturated.

    It has no current input (as in the paper); ``current_ned`` is ignored.
    """

    name = "mpc"

    def __init__(
        self,
        settings: Mapping[str, Any] | None = None,
        vehicle: Mapping[str, Any] | None = None,
        precision: str = "double",
    ):
        self.ctl = native_controller(precision, settings, vehicle)
        s = self.ctl.settings
        self.ts = float(s["ts"])
        self.np = int(s["outer"]["np"])
        self.tau_max = np.asarray(s["inner"]["u_max"], dtype=float)
        # the controller's model: the C library's vehicle with the scenario's overrides
        from .native import struct_to_dict

        model = struct_to_dict(self.ctl.ffi, self.ctl.cdata.vehicle)
        self.model = pl.VehicleParams.from_overrides(_model_fields(model))

    def reset(self) -> None:
        self.ctl.reset()
        self._tau_held = None

    def step(self, t: float, eta, nu, traj: Trajectory, current_ned) -> ControlOutput:
        ref = traj.horizon(t, self.ts, self.np, float(eta[4]))
        r = self.ctl.step_outer(eta, nu, ref, None)
        nu = np.asarray(nu, dtype=float)
        p = self.model
        tau = (
            p.mass_diag * (r.nu_cmd - nu) / self.ts
            + pl.coriolis_matrix(p, nu) @ nu
            + pl.damping_matrix(p, nu) @ nu
            + pl.restoring(p, eta)
        )
        tau = self._bounded(np.clip(tau, -self.tau_max, self.tau_max))
        return ControlOutput(tau=tau, nu_cmd=r.nu_cmd, outer=r.outer, inner=None)


def _model_fields(vehicle: Mapping[str, Any]) -> dict[str, Any]:
    keep = {f for f in pl.VehicleParams.__dataclass_fields__}
    return {k: v for k, v in dict(vehicle).items() if k in keep}


#: TSMC defaults (docs/baselines.md): per-DOF gains in eta coordinates. Linear
#: axes: the best mean error over the three paper scenarios of a 54-point grid
#: (beta in {0.3, 0.6, 1}, k in {0.1, 0.3, 0.6}, phi in {0.2, 0.5, 1}, p/q in {1.4, 1.7});
#: angles: the gentlest of a 16-point grid that keeps the same error, chosen to
#: stop the sampled-data limit cycle in pitch and yaw (mean |d tau_q| per sample
#: 0.5 N m instead of 6.8 N m).
TSMC_DEFAULTS: dict[str, Any] = {
    "ts": 0.5,
    "beta": [0.6, 0.6, 0.6, 0.3, 0.3],
    "p_over_q": 1.4,
    "k": [0.6, 0.6, 0.6, 0.1, 0.1],
    "phi": [0.2, 0.2, 0.2, 0.3, 0.3],
}


class TerminalSlidingMode(IncrementBound):
    """Nonsingular terminal sliding-mode tracking controller in eta coordinates.

    e = eta - eta_d (yaw wrapped), e_dot = J(eta) nu - eta_d_dot;
    s = e + (1/beta) sig(e_dot)^(p/q), 1 < p/q < 2 (Feng, Yu, Man 2002);
    e_ddot_cmd = -beta (q/p) sig(e_dot)^(2 - p/q) - k sat(s/phi);
    nu_dot_cmd = J^-1 (eta_d_ddot + e_ddot_cmd - J_dot nu);
    tau = M nu_dot_cmd + C(nu) nu + D(nu) nu + g(eta), saturated, on the
    controller's model. No current input: the switching term absorbs it.
    """

    name = "tsmc"

    def __init__(
        self,
        settings: Mapping[str, Any] | None = None,
        vehicle: Mapping[str, Any] | None = None,
        precision: str = "double",
        tau_max=None,
    ):
        cfg = dict(TSMC_DEFAULTS)
        for k, v in (settings or {}).items():
            if k not in TSMC_DEFAULTS:
                raise ConfigError(f"tsmc.{k}: unknown key (expected one of {sorted(TSMC_DEFAULTS)})")
            cfg[k] = v
        ts = cfg["ts"]
        if isinstance(ts, bool) or not isinstance(ts, (int, float)) or not (math.isfinite(ts) and ts > 0):
            raise ConfigError(f"tsmc.ts: expected a positive number of seconds, got {ts!r}")
        self.ts = float(ts)
        self.beta = _vec5("tsmc.beta", cfg["beta"])
        self.k = _vec5("tsmc.k", cfg["k"])
        self.phi = _vec5("tsmc.phi", cfg["phi"])
        pq = cfg["p_over_q"]
        if isinstance(pq, bool) or not isinstance(pq, (int, float)) or not 1.0 < pq < 2.0:
            raise ConfigError(f"tsmc.p_over_q: expected a number in (1, 2), got {pq!r}")
        self.pq = float(pq)
        self.model = pl.VehicleParams.from_overrides(_model_fields(vehicle or {}))
        self.tau_max = _tau_max() if tau_max is None else np.asarray(tau_max, dtype=float)

    def reset(self) -> None:
        self._tau_held = None

    def step(self, t: float, eta, nu, traj: Trajectory, current_ned) -> ControlOutput:
        eta = np.asarray(eta, dtype=float)
        nu = np.asarray(nu, dtype=float)
        eta_d, eta_d_dot, eta_d_ddot = traj.eta_rates(t)
        j = pl.kinematics_j(eta)
        e = eta - eta_d
        e[3:] = [wrap_pi(x) for x in e[3:]]
        eta_dot = j @ nu
        e_dot = eta_dot - eta_d_dot
        pq = self.pq
        sig = np.sign(e_dot) * np.abs(e_dot) ** pq
        s = e + sig / self.beta
        e_ddot = -self.beta / pq * np.sign(e_dot) * np.abs(e_dot) ** (2.0 - pq) - self.k * np.clip(
            s / self.phi, -1, 1
        )
        h = 1e-4
        j_dot = (pl.kinematics_j(eta + h * eta_dot) - j) / h
        nu_dot = np.linalg.solve(j, eta_d_ddot + e_ddot - j_dot @ nu)
        p = self.model
        tau = (
            p.mass_diag * nu_dot
            + pl.coriolis_matrix(p, nu) @ nu
            + pl.damping_matrix(p, nu) @ nu
            + pl.restoring(p, eta)
        )
        return ControlOutput(tau=self._bounded(np.clip(tau, -self.tau_max, self.tau_max)))


def make_controller(
    name: str,
    config: Mapping[str, Any] | None,
    vehicle: Mapping[str, Any] | None,
    precision: str = "double",
    dlmpc_settings: Mapping[str, Any] | None = None,
):
    """Build a controller by name. ``config`` is that controller's settings table.

    Raises ConfigError for an unknown name or setting.
    """
    if name == "dlmpc":
        return DoubleLoopMPC(config, vehicle, precision)
    if name == "mpc":
        return ConventionalMPC(config, vehicle, precision)
    if name == "tsmc":
        return TerminalSlidingMode(config, vehicle, precision)
    raise ConfigError(f"controller: unknown name {name!r} (expected one of {', '.join(CONTROLLERS)})")
