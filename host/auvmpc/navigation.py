"""Navigation as a real ODOMETRY source gives it: noisy, at an update rate, late.

A scenario's ``[navigation]`` table (docs/scenarios.md): white Gaussian noise
per axis on position (north, east), depth, attitude (pitch, yaw), body
velocity (u, v, w) and body rates (q, r); solutions every 1 / rate_hz
seconds, each of the true state at its time, arriving ``latency`` seconds
later. At plant step i the controller (SIL), and the firmware through
ODOMETRY (HIL, PIL), see the newest solution that has arrived; before the
first one arrives, the solution of t = 0. Both periods are whole plant steps.
Every draw comes up front from its own stream of the scenario's seed (apart
from the current's: a run with and without a navigation table has the same
current).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The columns of the noise: x y z theta psi u v w q r.
_COLS = 10
#: Most plant steps of a period or a latency (a run has at most 500 000 plant steps).
_MAX_STEPS = 1_000_000
#: Seed stream of the navigation noise ("nav").
_STREAM = 0x6E6176

#: A realistic level (docs/scenarios.md): a DVL-aided INS with a depth sensor.
REALISTIC = {
    "position_sigma": [0.05, 0.05],
    "depth_sigma": 0.02,
    "attitude_sigma": [0.0035, 0.0087],
    "velocity_sigma": [0.01, 0.01, 0.01],
    "rate_sigma": [0.002, 0.002],
    "rate_hz": 10.0,
    "latency": 0.1,
}


@dataclass(frozen=True)
class NavigationSpec:
    sigma: tuple[float, ...]  # 10 standard deviations, x y z theta psi u v w q r
    period_steps: int
    latency_steps: int

    @classmethod
    def from_table(cls, t: dict[str, Any], dt: float) -> NavigationSpec:
        """From a validated [navigation] table; a bad value raises ValueError(key, value, expected)."""
        for k in ("position_sigma", "attitude_sigma", "velocity_sigma", "rate_sigma"):
            if any(x < 0 for x in t.get(k, [])):
                raise ValueError(k, t[k], "standard deviations >= 0")
        pos = t.get("position_sigma", [0.0, 0.0])
        att = t.get("attitude_sigma", [0.0, 0.0])
        vel = t.get("velocity_sigma", [0.0, 0.0, 0.0])
        rat = t.get("rate_sigma", [0.0, 0.0])
        sigma = (*pos, float(t.get("depth_sigma", 0.0)), *att, *vel, *rat)
        hz = float(t.get("rate_hz", 1.0 / dt))
        period = 1.0 / (hz * dt) if hz > 0 else math.inf
        if not (math.isfinite(period) and period <= _MAX_STEPS):  # (the scenario's limits say more, earlier)
            raise ValueError("rate_hz", t.get("rate_hz"), f"a rate of at least 1 / ({_MAX_STEPS} plant steps)")
        steps = round(period)
        if steps < 1 or abs(period - steps) > 1e-6 * max(1.0, period):
            raise ValueError("rate_hz", t.get("rate_hz"), f"1 / (a whole number of plant steps of {dt:g} s), "
                             f"at most {1.0 / dt:g} Hz")
        lat = float(t.get("latency", 0.0))
        if not (math.isfinite(lat / dt) and 0 <= lat / dt <= _MAX_STEPS):
            raise ValueError("latency", t.get("latency"), f"0 to {_MAX_STEPS} plant steps")
        lsteps = round(lat / dt)
        if abs(lat / dt - lsteps) > 1e-6 * max(1.0, lat / dt):
            raise ValueError("latency", t.get("latency"), f"a whole number of plant steps of {dt:g} s")
        return cls(sigma=tuple(float(x) for x in sigma), period_steps=int(steps), latency_steps=int(lsteps))

    def realize(self, n_steps: int, seed: int) -> Navigation:
        n = n_steps // self.period_steps + 2
        rng = np.random.default_rng([int(seed), _STREAM])
        noise = rng.standard_normal((n, _COLS)) * np.asarray(self.sigma)
        return Navigation(self, noise)


class Navigation:
    """One run's navigation: record() the true state every plant step, seen() what the source gives."""

    def __init__(self, spec: NavigationSpec, noise: np.ndarray):
        self.spec = spec
        self.noise = noise
        self._solutions: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def record(self, i: int, eta, nu) -> None:
        """The true state at plant step i (kept when a solution is taken there)."""
        if i % self.spec.period_steps == 0:
            j = i // self.spec.period_steps
            w = self.noise[j]
            self._solutions[j] = (np.asarray(eta, dtype=float) + w[:5], np.asarray(nu, dtype=float) + w[5:])

    def seen(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """The newest solution that has arrived at plant step i (record(i, ...) first)."""
        arrived = i - self.spec.latency_steps
        j = max(arrived, 0) // self.spec.period_steps
        eta, nu = self._solutions[j]
        return eta.copy(), nu.copy()


def describe(spec: NavigationSpec | None, dt: float) -> dict[str, Any] | None:
    """The spec as JSON (for a run's config)."""
    if spec is None:
        return None
    s = spec.sigma
    return {"position_sigma": list(s[:2]), "depth_sigma": s[2], "attitude_sigma": list(s[3:5]),
            "velocity_sigma": list(s[5:8]), "rate_sigma": list(s[8:10]),
            "rate_hz": 1.0 / (spec.period_steps * dt) if math.isfinite(dt) else None,
            "latency": spec.latency_steps * dt}


#: The smallest standard deviation the estimator is given for an axis the source measures exactly.
SIGMA_FLOOR = (0.002, 0.002, 0.002, 0.0002, 0.0002, 0.0005, 0.0005, 0.0005, 0.0002, 0.0002)


def estimator_config(spec: NavigationSpec | None, dt: float, overrides: dict[str, Any] | None = None
                     ) -> tuple[dict[str, Any], int]:
    """The estimator's configuration (auvmpc_est_config_t fields) for this navigation source, and the
    age its solutions have when they arrive (us): nav_sigma from the source's figures (floored at
    SIGMA_FLOOR), everything else the library's defaults unless overridden."""
    cfg: dict[str, Any] = {}
    lat_us = 0
    if spec is not None:
        cfg["nav_sigma"] = [max(float(s), f) for s, f in zip(spec.sigma, SIGMA_FLOOR)]
        lat_us = round(spec.latency_steps * dt * 1e6)
    cfg.update(overrides or {})
    return cfg, lat_us
