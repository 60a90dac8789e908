"""Ocean-current disturbances, all given in NED (m/s).

The total current at time t is the sum of

* a constant current ``current_ned`` (the paper's u_c = v_c = 0.15 m/s, eq. 61);
* the paper's random disturbance (eq. 62): ``sigma * N(0, 1)`` north and east,
  drawn once per sample period ``hold`` and held over it;
* a first-order Gauss-Markov current per axis (as UUV simulators offer):
  ``dv = -(v - mean)/T dt + sigma sqrt(2/T) dW``, so ``sigma`` is its stationary
  standard deviation; discretised exactly at the plant step.

Everything random is drawn up front from ``numpy.random.default_rng(seed)``, so a
run is a pure function of its seed. ``told`` says whether the controller is told
the current (the total at the sample instant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GaussMarkov:
    """First-order Gauss-Markov current: mean (NED, 3), time constant (s), stationary sigma (m/s)."""

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time_constant: float = 60.0
    sigma: float = 0.0


@dataclass(frozen=True)
class DisturbanceSpec:
    """What a scenario says about the water."""

    current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    random_sigma: float = 0.0
    random_hold: float = 0.5
    gauss_markov: GaussMarkov | None = None
    told: bool = True

    def persistence(self, ts: float) -> float:
        """Correlation of the current's deviation from its mean one sample ``ts`` apart.

        What a controller told the current should assume for its forecast
        (``current_persistence``): 0 for the paper's draw per sample, exp(-ts/T)
        for a Gauss-Markov current, their variance-weighted mix for both, 1 when
        nothing varies (a constant current: the forecast is the current itself).
        """
        if not (ts > 0):
            raise ValueError(f"persistence: ts must be > 0, got {ts!r}")
        var_r = 2.0 * self.random_sigma**2
        gm = self.gauss_markov
        var_g = 3.0 * gm.sigma**2 if gm is not None else 0.0
        if var_r + var_g == 0.0:
            return 1.0
        c_r = max(0.0, 1.0 - ts / self.random_hold)
        c_g = math.exp(-ts / gm.time_constant) if gm is not None else 0.0
        return (var_r * c_r + var_g * c_g) / (var_r + var_g)

    def realize(self, n_steps: int, dt: float, seed: int) -> CurrentSeries:
        """Draw the current at every plant step 0..n_steps-1 (held over each step)."""
        if n_steps < 1 or not (dt > 0):
            raise ValueError("realize: need n_steps >= 1 and dt > 0")
        rng = np.random.default_rng(seed)
        t = np.arange(n_steps) * dt
        cur = np.tile(np.asarray(self.current_ned, dtype=float), (n_steps, 1))
        if self.random_sigma > 0:
            hold_idx = np.floor(t / self.random_hold + 1e-9).astype(int)
            draws = self.random_sigma * rng.standard_normal((int(hold_idx[-1]) + 1, 2))
            cur[:, :2] += draws[hold_idx]
        gm = self.gauss_markov
        if gm is not None and (gm.sigma > 0 or any(gm.mean)):
            mean = np.asarray(gm.mean, dtype=float)
            phi = math.exp(-dt / gm.time_constant)
            s = gm.sigma * math.sqrt(1.0 - phi * phi)
            noise = rng.standard_normal((n_steps, 3)) if gm.sigma > 0 else np.zeros((n_steps, 3))
            # starts in its stationary distribution so the first 20 s are not special
            dev = gm.sigma * noise[0]
            out = np.empty((n_steps, 3))
            for k in range(n_steps):
                out[k] = mean + dev
                dev = phi * dev + s * noise[k]
            cur += out
        return CurrentSeries(dt=dt, values=cur)


@dataclass
class CurrentSeries:
    """The current at each plant step (NED, m/s), held over the step."""

    dt: float
    values: np.ndarray

    def at_step(self, k: int) -> np.ndarray:
        return self.values[min(k, len(self.values) - 1)]
