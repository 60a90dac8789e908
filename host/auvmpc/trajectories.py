"""Reference trajectories, computed by the firmware's C module (firmware/src/ref_*.c).

There is no Python reference generator: SIL, HIL, PIL and uploaded missions
fly the same C code (through cffi here), so a reference cannot drift between
them. This module only holds the C state and calls it.

* :class:`Spiral` -- the paper's spiral, a function of time. ``scheme``
  chooses how the MPC's horizon is filled: ``"sampled"`` (the host SIL's:
  every row sampled in double; the paper tables were made with it) or
  ``"rotated"`` (the firmware's, in the firmware's precision and clock:
  what a HIL/PIL run flies).
* :class:`Path` -- waypoints or a station: from the vehicle's pose when the
  run starts through the points with a jerk-limited speed profile, corner
  arcs flown within the yaw-rate, pitch-rate and acceleration limits, and a
  leash (auvmpc_ref_path_t). It has a state: :meth:`Reference.update` runs
  once per control step (the leash looks at the vehicle there).

Interface used by the simulators and the controllers: ``start(eta0)`` once,
``update(t, eta, ts, n)`` at each control step before the controller,
``horizon(t, ts, n, psi_now)`` (the rows the controller gets), ``eta(t)``
(the logged reference, yaw wrapped) and ``eta_rates(t)`` (the TSMC's
eta_d, its rate and acceleration).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

NDOF = 5

#: Defaults of a path's limits (scenario keys of docs/scenarios.md).
PATH_DEFAULTS = {
    "accel": 0.1,
    "jerk": 0.1,
    "yaw_rate": 0.04,
    "pitch_rate": 0.04,
    "blend": 5.0,
    "leash": 5.0,
}
#: Largest number of points of a path (AUVMPC_REF_POINTS_MAX - 1).
POINTS_MAX = 64
#: Pitch limit of path references, rad (AUVMPC_REF_PITCH_MAX).
PITCH_MAX = 0.5


def wrap_pi(a):
    """Wrap an angle (or array) to (-pi, pi]."""
    w = np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    w = np.where(w == -math.pi, math.pi, w)
    return float(w) if np.ndim(w) == 0 else w


def _lib(precision: str):
    from .native import load

    return load(precision)


class Trajectory:
    """Base of the references: the interface the simulators and controllers use."""

    name = "trajectory"

    def start(self, eta0) -> None:
        """The run starts with the vehicle at pose eta0 (paths are planned from it)."""

    def update(self, t: float, eta, ts: float, n: int) -> None:
        """One control step at time t with the vehicle's (measured) pose eta."""

    def horizon(self, t: float, ts: float, n: int, psi_now: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def eta(self, t: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def eta_rates(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError


@dataclass
class Spiral(Trajectory):
    """The paper's spiral, eq. (63): x = c_x + R sin(w t), y = c_y + R cos(w t), z = c_z + z_rate t.

    scheme "sampled": the host SIL's horizon (double); "rotated": the
    firmware's (auvmpc_ref_spiral_horizon) in ``precision``, from the
    firmware's float clock (microseconds since the start times 1e-6).
    """

    radius: float = 10.0
    omega: float = 0.03
    z_rate: float = -0.05
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scheme: str = "sampled"
    precision: str = "double"
    name = "spiral"

    def __post_init__(self) -> None:
        if self.scheme not in ("sampled", "rotated"):
            raise ValueError(f"spiral scheme: expected sampled or rotated, got {self.scheme!r}")
        self._c: dict[str, Any] = {}

    def __getstate__(self):
        d = dict(self.__dict__)
        d["_c"] = {}  # C objects are re-made on demand
        return d

    def _spiral(self, precision: str):
        s = self._c.get(precision)
        if s is None:
            ffi, _ = _lib(precision)
            s = ffi.new("auvmpc_ref_spiral_t *")
            s.radius, s.omega, s.vz = self.radius, self.omega, self.z_rate
            s.cx, s.cy, s.z0 = self.center
            self._c[precision] = s
        return s

    def _sample(self, t: float):
        ffi, lib = _lib("double")
        eta = ffi.new("auvmpc_real_t[5]")
        dot = ffi.new("auvmpc_real_t[5]")
        acc = ffi.new("auvmpc_real_t[3]")
        lib.auvmpc_ref_spiral_sample_sampled(self._spiral("double"), t, eta, dot, acc)
        return np.array(list(eta)), np.array(list(dot)), np.array(list(acc))

    def eta(self, t: float) -> np.ndarray:
        """eta_d(t), yaw wrapped (the host's sampling, double)."""
        return self._sample(t)[0]

    def eta_rates(self, t: float, h: float = 1e-3):
        """eta_d, eta_d_dot, eta_d_ddot (angle accelerations by central differences)."""
        eta, dot, acc = self._sample(t)
        dp = self._sample(t + h)[1]
        dm = self._sample(max(t - h, 0.0))[1]
        span = h + min(h, t)
        ddot = np.array([acc[0], acc[1], acc[2], (dp[3] - dm[3]) / span, (dp[4] - dm[4]) / span])
        return eta, dot, ddot

    def firmware_now(self, t: float, psi_now: float = 0.0) -> np.ndarray:
        """The pose at t as the firmware computes it (scheme rotated, its precision; yaw within pi of psi_now)."""
        ffi, lib = _lib(self.precision)
        now = ffi.new("auvmpc_real_t[5]")
        lib.auvmpc_ref_spiral_horizon(self._spiral(self.precision), t, 0.0, 0, psi_now, now, ffi.NULL)
        return np.array(list(now))

    def horizon(self, t: float, ts: float, n: int, psi_now: float) -> np.ndarray:
        """eta_d at t + ts, ..., t + n ts, yaw continuous and within pi of psi_now."""
        if self.scheme == "sampled":
            ffi, lib = _lib("double")
            rows = ffi.new("auvmpc_real_t[]", n * NDOF)
            lib.auvmpc_ref_spiral_horizon_sampled(self._spiral("double"), t, ts, n, psi_now, rows)
            return np.frombuffer(ffi.buffer(rows), dtype=np.float64).reshape(n, NDOF).copy()
        ffi, lib = _lib(self.precision)
        real = np.float32 if self.precision == "float" else np.float64
        t_us = round(t * 1e6)
        tf = float(real(t_us) * real(1e-6)) if t_us > 0 else 0.0
        rows = ffi.new("auvmpc_real_t[]", n * NDOF)
        lib.auvmpc_ref_spiral_horizon(self._spiral(self.precision), tf, ts, n, psi_now, ffi.NULL, rows)
        return np.frombuffer(ffi.buffer(rows), dtype=real).reshape(n, NDOF).astype(float)


@dataclass
class Path(Trajectory):
    """Waypoints (or a station: one point and a final attitude) flown from the start pose.

    points: [north, east, down] rows (at most POINTS_MAX); limits: speed,
    accel, jerk, yaw_rate, pitch_rate, blend, leash (auvmpc_ref_limits_t);
    final_theta, final_psi: the attitude to end with (final_psi None: the
    last leg's heading); start_time: the reference waits at the start pose
    until then; precision: of the C module (the firmware's, for HIL).
    """

    points: list = field(default_factory=list)
    speed: float = 0.5
    accel: float = PATH_DEFAULTS["accel"]
    jerk: float = PATH_DEFAULTS["jerk"]
    yaw_rate: float = PATH_DEFAULTS["yaw_rate"]
    pitch_rate: float = PATH_DEFAULTS["pitch_rate"]
    blend: float = PATH_DEFAULTS["blend"]
    leash: float = PATH_DEFAULTS["leash"]
    final_theta: float = 0.0
    final_psi: float | None = None
    start_time: float = 0.0
    precision: str = "double"
    name: str = "waypoints"

    def __post_init__(self) -> None:
        self.points = [list(map(float, p)) for p in self.points]
        if len(self.points) > POINTS_MAX:
            raise ValueError(f"at most {POINTS_MAX} points, got {len(self.points)}")
        self._path: Any = None
        self._real = np.float32 if self.precision == "float" else np.float64
        self._t_k = 0.0
        self._tau = (0.0, 0.0)
        self._rows: np.ndarray | None = None
        self._now: np.ndarray | None = None
        self.start(np.zeros(NDOF))

    def __getstate__(self):
        d = dict(self.__dict__)
        for k in ("_path", "_rows", "_now"):
            d[k] = None
        d["_real"] = None
        return d

    def __setstate__(self, d):
        self.__dict__.update(d)
        self._real = np.float32 if self.precision == "float" else np.float64
        self.start(np.zeros(NDOF))

    def limits(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in ("speed", "accel", "jerk", "yaw_rate", "pitch_rate",
                                                      "blend", "leash")}

    def start(self, eta0) -> None:
        from .native import AuvmpcError, _check

        ffi, lib = _lib(self.precision)
        lim = ffi.new("auvmpc_ref_limits_t *", self.limits())
        path = ffi.new("auvmpc_ref_path_t *")
        start = ffi.new("auvmpc_real_t[5]", [float(x) for x in eta0])
        pts = ffi.new("auvmpc_real_t[]", [x for p in self.points for x in p] or [0.0])
        psi = math.nan if self.final_psi is None else float(self.final_psi)
        err = lib.auvmpc_ref_path_init(path, lim, start, pts, len(self.points), self.final_theta, psi)
        try:
            _check(lib, ffi, err, "path")
        except AuvmpcError as exc:
            raise ValueError(str(exc)) from None
        self._path = path
        self._t_k = 0.0
        self._tau = (0.0, 0.0)
        self._rows = None
        self._now = None

    @property
    def cdata(self):
        """The auvmpc_ref_path_t (state: tau, rate, lag, held)."""
        return self._path

    @property
    def duration(self) -> float:
        """Path time from the start to the end of the last turn, s."""
        return float(self._path.t_end)

    def update(self, t: float, eta, ts: float, n: int) -> None:
        ffi, lib = _lib(self.precision)
        dt = ts if t >= self.start_time - 1e-9 else 0.0
        e = ffi.new("auvmpc_real_t[5]", [float(x) for x in eta])
        now = ffi.new("auvmpc_real_t[5]")
        rows = ffi.new("auvmpc_real_t[]", max(n, 1) * NDOF)
        tau0 = float(self._path.tau)
        lib.auvmpc_ref_path_update(self._path, dt, e, n, now, rows)
        self._t_k = float(t)
        self._ts = float(ts)
        self._tau = (tau0, float(self._path.tau))
        self._now = np.array(list(now))
        self._rows = np.frombuffer(ffi.buffer(rows), dtype=self._real)[: n * NDOF].reshape(n, NDOF).astype(float)

    def horizon(self, t: float, ts: float, n: int, psi_now: float) -> np.ndarray:
        if self._rows is None or len(self._rows) != n:
            raise RuntimeError("Path.horizon: call update(t, eta, ts, n) at the control step first")
        return self._rows.copy()

    def _tau_at(self, t: float) -> float:
        tau0, tau1 = self._tau
        if self._rows is None or self._ts <= 0:
            return tau0
        a = min(max((t - self._t_k) / self._ts, 0.0), 1.0)
        return tau0 + a * (tau1 - tau0)

    def eval(self, tau: float):
        """Pose, its d/dtau and the position's d^2/dtau^2 at path time tau."""
        ffi, lib = _lib(self.precision)
        eta = ffi.new("auvmpc_real_t[5]")
        dot = ffi.new("auvmpc_real_t[5]")
        acc = ffi.new("auvmpc_real_t[3]")
        lib.auvmpc_ref_path_eval(self._path, tau, eta, dot, acc)
        return np.array(list(eta)), np.array(list(dot)), np.array(list(acc))

    def eta(self, t: float) -> np.ndarray:
        eta = self.eval(self._tau_at(t))[0]
        eta[4] = wrap_pi(eta[4])
        return eta

    def eta_rates(self, t: float, h: float = 1e-3):
        tau = self._tau_at(t)
        rate = float(self._path.rate)
        eta, dot, acc = self.eval(tau)
        eta[4] = wrap_pi(eta[4])
        dp = self.eval(tau + h)[1]
        dm = self.eval(max(tau - h, 0.0))[1]
        span = h + min(h, tau)
        ddot = np.concatenate([acc, (dp[3:] - dm[3:]) / span]) * rate * rate
        return eta, dot * rate, ddot
