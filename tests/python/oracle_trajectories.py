"""Test oracle only: the Python reference generators the host used before the C module
(firmware/src/ref_*.c). Kept to check the C spiral bit for bit against the code the
paper tables of docs/results.md were made with. Not imported by the package.

Reference trajectories: position p_d(t) in NED with theta_d, psi_d from the path tangent.

Each trajectory gives ``eta_d(t) = [x y z theta psi]`` and its first two time
derivatives. theta_d = atan2(-z_dot, |(x_dot, y_dot)|) (nose up when rising,
z is down), psi_d = atan2(y_dot, x_dot), wrapped to (-pi, pi]. Where the path
stands still (station hold, end of a waypoint path) the attitude is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_pi(a):
    """Wrap an angle (or array) to (-pi, pi]."""
    w = np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi
    w = np.where(w == -math.pi, math.pi, w)
    return float(w) if np.ndim(w) == 0 else w


def _attitude(pd, pdd, hold):
    """theta, psi and their rates from position derivatives (hold=(theta, psi) when at rest)."""
    xd, yd, zd = pd
    xdd, ydd, zdd = pdd
    h2 = xd * xd + yd * yd
    h = math.sqrt(h2)
    if h < 1e-9 and abs(zd) < 1e-9:
        return hold[0], hold[1], 0.0, 0.0
    if h < 1e-9:
        theta = math.atan2(-zd, 0.0)
        return theta, hold[1], 0.0, 0.0
    psi = math.atan2(yd, xd)
    psi_dot = (xd * ydd - yd * xdd) / h2
    h_dot = (xd * xdd + yd * ydd) / h
    theta = math.atan2(-zd, h)
    theta_dot = (h * (-zdd) + zd * h_dot) / (h2 + zd * zd)
    return theta, psi, theta_dot, psi_dot


class Trajectory:
    """Base class: subclasses give position and its first two derivatives."""

    name = "trajectory"
    hold_attitude = (0.0, 0.0)

    def position(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def hold_at(self, t: float) -> tuple[float, float]:
        """Attitude (theta, psi) to hold where the path stands still."""
        return self.hold_attitude

    def eta(self, t: float) -> np.ndarray:
        """eta_d(t), yaw wrapped."""
        p, pd, pdd = self.position(t)
        th, ps, _, _ = _attitude(pd, pdd, self.hold_at(t))
        return np.array([p[0], p[1], p[2], th, wrap_pi(ps)])

    def eta_rates(self, t: float, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """eta_d, eta_d_dot, eta_d_ddot (angle accelerations by central differences)."""
        p, pd, pdd = self.position(t)
        th, ps, thd, psd = _attitude(pd, pdd, self.hold_at(t))
        eta = np.array([p[0], p[1], p[2], th, wrap_pi(ps)])
        eta_dot = np.array([pd[0], pd[1], pd[2], thd, psd])
        _, pdp, pddp = self.position(t + h)
        _, pdm, pddm = self.position(max(t - h, 0.0))
        _, _, thp, psp = _attitude(pdp, pddp, self.hold_at(t + h))
        _, _, thm, psm = _attitude(pdm, pddm, self.hold_at(max(t - h, 0.0)))
        span = h + min(h, t)
        eta_ddot = np.array([pdd[0], pdd[1], pdd[2], (thp - thm) / span, (psp - psm) / span])
        return eta, eta_dot, eta_ddot

    def horizon(self, t: float, ts: float, n: int, psi_now: float) -> np.ndarray:
        """eta_d(t + i ts) for i = 1..n, yaw unwrapped along the horizon and placed
        within pi of the measured yaw ``psi_now`` (so that no row jumps by 2 pi)."""
        rows = np.array([self.eta(t + i * ts) for i in range(1, n + 1)])
        psi = np.unwrap(rows[:, 4])
        psi += 2.0 * math.pi * round((psi_now - psi[0]) / (2.0 * math.pi))
        rows[:, 4] = psi
        return rows


@dataclass
class Spiral(Trajectory):
    """The paper's spiral, eq. (63): x = c_x + R sin(w t), y = c_y + R cos(w t), z = c_z + z_rate t."""

    radius: float = 10.0
    omega: float = 0.03
    z_rate: float = -0.05
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name = "spiral"

    def position(self, t):
        R, w = self.radius, self.omega
        s, c = math.sin(w * t), math.cos(w * t)
        cx, cy, cz = self.center
        p = np.array([cx + R * s, cy + R * c, cz + self.z_rate * t])
        pd = np.array([R * w * c, -R * w * s, self.z_rate])
        pdd = np.array([-R * w * w * s, -R * w * w * c, 0.0])
        return p, pd, pdd


@dataclass
class Station(Trajectory):
    """Hold a position and attitude."""

    position_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    theta: float = 0.0
    psi: float = 0.0
    name = "station"

    def __post_init__(self) -> None:
        self.hold_attitude = (self.theta, self.psi)

    def position(self, t):
        z = np.zeros(3)
        return np.asarray(self.position_ned, dtype=float), z, z.copy()


class Waypoints(Trajectory):
    """A waypoint path flown at a cruise speed, time-parameterized by arc length.

    The polyline's corners are replaced by quadratic Bezier blends that start
    ``blend`` metres before the corner (at most half of either leg), so the
    heading turns smoothly. Before ``start_time`` and after the last point the
    reference stands still.
    """

    name = "waypoints"

    def __init__(self, points, speed: float, blend: float = 2.0, start_time: float = 0.0):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise ValueError("waypoints: expected at least two [north, east, down] points")
        if not speed > 0:
            raise ValueError("waypoints: speed must be > 0")
        legs = np.diff(pts, axis=0)
        if np.any(np.linalg.norm(legs, axis=1) < 1e-6):
            raise ValueError("waypoints: two consecutive points coincide")
        self.speed = float(speed)
        self.start_time = float(start_time)
        # pieces: ("line", p0, p1) or ("bezier", p0, c, p2) with arc-length tables
        self.pieces: list[tuple] = []
        start = pts[0]
        for i in range(1, len(pts) - 1):
            a, b, c = pts[i - 1], pts[i], pts[i + 1]
            d = min(blend, 0.5 * np.linalg.norm(b - a), 0.5 * np.linalg.norm(c - b))
            u_in = (b - a) / np.linalg.norm(b - a)
            u_out = (c - b) / np.linalg.norm(c - b)
            p_in, p_out = b - d * u_in, b + d * u_out
            self._add_line(start, p_in)
            self._add_bezier(p_in, b, p_out)
            start = p_out
        self._add_line(start, pts[-1])
        self.lengths = np.array([pc[-1] for pc in self.pieces])
        self.cum = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.total = float(self.cum[-1])
        first = self.pieces[0]
        d0 = first[2] - first[1]
        h0 = math.hypot(d0[0], d0[1])
        self.hold_attitude = (math.atan2(-d0[2], h0), math.atan2(d0[1], d0[0]) if h0 > 0 else 0.0)
        self.points = pts
        _, pd, pdd = self._eval(len(self.pieces) - 1, self.pieces[-1][-1] - 1e-9)
        th, ps, _, _ = _attitude(pd, pdd, self.hold_attitude)
        self.hold_end = (th, ps)

    def hold_at(self, t: float) -> tuple[float, float]:
        return self.hold_end if self.speed * (t - self.start_time) >= self.total else self.hold_attitude

    def _add_line(self, p0, p1):
        length = float(np.linalg.norm(p1 - p0))
        if length > 1e-9:
            self.pieces.append(("line", p0.copy(), p1.copy(), length))

    def _add_bezier(self, p0, c, p2):
        us = np.linspace(0.0, 1.0, 129)
        pts = ((1 - us) ** 2)[:, None] * p0 + (2 * (1 - us) * us)[:, None] * c + (us**2)[:, None] * p2
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s_tab = np.concatenate([[0.0], np.cumsum(seg)])
        if s_tab[-1] > 1e-9:
            self.pieces.append(("bezier", p0.copy(), c.copy(), p2.copy(), us, s_tab, float(s_tab[-1])))

    def position(self, t):
        s = self.speed * (t - self.start_time)
        zero = np.zeros(3)
        if s <= 0.0:
            return self.points[0].copy(), zero, zero.copy()
        if s >= self.total:
            last = self.pieces[-1]
            end = last[2] if last[0] == "line" else last[3]
            return end.copy(), zero, zero.copy()
        i = int(np.searchsorted(self.cum, s, side="right") - 1)
        i = min(max(i, 0), len(self.pieces) - 1)
        return self._eval(i, s - self.cum[i])

    def _eval(self, i, s_local):
        pc = self.pieces[i]
        v = self.speed
        if pc[0] == "line":
            _, p0, p1, length = pc
            tangent = (p1 - p0) / length
            return p0 + s_local * tangent, v * tangent, np.zeros(3)
        _, p0, c, p2, us, s_tab, _ = pc
        u = float(np.interp(s_local, s_tab, us))
        pos = (1 - u) ** 2 * p0 + 2 * (1 - u) * u * c + u * u * p2
        b1 = 2 * (1 - u) * (c - p0) + 2 * u * (p2 - c)
        b2 = 2 * (p2 - 2 * c + p0)
        speed_u = float(np.linalg.norm(b1))
        tangent = b1 / speed_u
        curv = (b2 - (b2 @ tangent) * tangent) / (speed_u * speed_u)
        return pos, v * tangent, v * v * curv
