"""What a bound on the force increment costs under the paper's random current.

The paper's random disturbance (eq. 62) is a current drawn afresh every 0.5 s
sample, 0.2 m/s per axis north and east. Not told it, no controller can know
the coming sample's push; what decides the error is how fast feedback undoes
the last one. The designed MPC may step its forces by at most 50 N a sample
(the paper's hard bound); the TSMC baseline has no bound and steps by up to
240 N. This study asks whether *any* controller held to the bound could reach
the unbounded TSMC's error, on a reduced model where the best bounded
controller can be computed: north and east decoupled, each

    m v' = tau - d_lin (v - c) - d_quad |v - c| (v - c),    p' = v,

with the paper vehicle's surge and sway mass and damping, regulated to the
origin (the error dynamics about a reference), tau held over each 0.5 s
sample, c the paper's draw. It runs, on the same draws:

* the TSMC of docs/baselines.md (its gains), unbounded and bounded;
* the TSMC retuned for the bound (a small grid, the best);
* a full-information constrained MPC per axis: state (p, v, tau(k-1)),
  the increments as inputs with the hard bound, horizon 12, the exact
  linear (ZOH) model about zero relative velocity, solved exactly (box QP,
  projected gradient to convergence), the best of a weight grid. Certainty
  equivalence (the coming current's mean, 0) is what an optimal controller
  does with a zero-mean draw it cannot see.

Printed: each controller's mean position error (norm of north and east, from
100 s of 200 s), per draw and over the draws, and the ratios to the unbounded
TSMC. ``python -m auvmpc.slewstudy`` (``make bench-slew``); docs/results.md.
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import plant as pl
from .controllers import TSMC_DEFAULTS

TS = 0.5  # s: the paper's sample period
SUB = 10  # plant steps per sample (0.05 s, as the scenarios)
SIGMA = 0.2  # m/s: the paper's draw per axis
DU = 50.0  # N per sample: the paper's bound on the force increment
TAU_MAX = 200.0  # N: the paper's amplitude limit


@dataclass(frozen=True)
class Axes:
    """Surge and sway of the paper vehicle (the controller's model is the plant's)."""

    m: np.ndarray
    d_lin: np.ndarray
    d_quad: np.ndarray

    @classmethod
    def paper(cls) -> Axes:
        p = pl.VehicleParams()
        return cls(
            m=np.asarray(p.mass_diag[:2], dtype=float),
            d_lin=np.asarray(p.d_lin[:2], dtype=float),
            d_quad=np.asarray(p.d_quad[:2], dtype=float),
        )


Controller = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def simulate(ax: Axes, ctl: Controller, draws: np.ndarray, du: float | None) -> float:
    """Mean position error (norm over both axes, at every plant step of the second half)."""
    n = len(draws)
    dt = TS / SUB
    p = np.zeros(2)
    v = np.zeros(2)
    tau = np.zeros(2)
    err = np.empty(n * SUB)
    for k in range(n):
        t = np.clip(ctl(p, v, tau), -TAU_MAX, TAU_MAX)
        if du is not None:
            t = tau + np.clip(t - tau, -du, du)
        tau = t
        c = draws[k]
        for j in range(SUB):
            vr = v - c
            a = (tau - ax.d_lin * vr - ax.d_quad * np.abs(vr) * vr) / ax.m
            p = p + v * dt
            v = v + a * dt
            err[k * SUB + j] = math.hypot(p[0], p[1])
    return float(err[len(err) // 2 :].mean())


def tsmc(ax: Axes, beta: float, k: float, phi: float, pq: float) -> Controller:
    """docs/baselines.md's TSMC on one axis pair, regulating to zero (e = p, e_dot = v)."""

    def ctl(p: np.ndarray, v: np.ndarray, _tau: np.ndarray) -> np.ndarray:
        s = p + np.sign(v) * np.abs(v) ** pq / beta
        acc = -beta / pq * np.sign(v) * np.abs(v) ** (2.0 - pq) - k * np.clip(s / phi, -1.0, 1.0)
        return ax.m * acc + ax.d_lin * v + ax.d_quad * np.abs(v) * v

    return ctl


def _zoh(m: float, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH of p' = v, m v' = tau - d v over TS: (A, B) of the state (p, v)."""
    a = d / m
    e = math.exp(-a * TS)
    ad = np.array([[1.0, (1.0 - e) / a], [0.0, e]])
    bd = np.array([(TS - (1.0 - e) / a) / d, (1.0 - e) / d])
    return ad, bd


def constrained_mpc(ax: Axes, q_p: float, q_v: float, r: float, horizon: int = 12, iters: int = 400) -> Controller:
    """Per axis: min sum q_p p^2 + q_v v^2 + r dtau^2 over the horizon, |dtau| <= DU, exactly."""
    mats = []
    for i in range(2):
        ad, bd = _zoh(float(ax.m[i]), float(ax.d_lin[i]))
        aa = np.zeros((3, 3))
        aa[:2, :2] = ad
        aa[:2, 2] = bd
        aa[2, 2] = 1.0
        ba = np.array([bd[0], bd[1], 1.0])
        sx = np.zeros((3 * horizon, 3))
        su = np.zeros((3 * horizon, horizon))
        powers = [np.eye(3)]
        for _ in range(horizon):
            powers.append(aa @ powers[-1])
        for row in range(horizon):
            sx[3 * row : 3 * row + 3] = powers[row + 1]
            for col in range(row + 1):
                su[3 * row : 3 * row + 3, col] = powers[row - col] @ ba
        qb = np.kron(np.eye(horizon), np.diag([q_p, q_v, 0.0]))
        h = su.T @ qb @ su + r * np.eye(horizon)
        g = su.T @ qb @ sx
        step = 1.0 / float(np.linalg.eigvalsh(h).max())
        mats.append((h, g, step))

    def ctl(p: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        out = np.empty(2)
        for i, (h, g, step) in enumerate(mats):
            f = g @ np.array([p[i], v[i], tau[i]])
            z = np.zeros(len(f))
            y = z.copy()
            t_k = 1.0
            for _ in range(iters):  # FISTA on the box: converges for this strictly convex QP
                z_new = np.clip(y - step * (h @ y + f), -DU, DU)
                t_new = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * t_k * t_k))
                y = z_new + (t_k - 1.0) / t_new * (z_new - z)
                z, t_k = z_new, t_new
            out[i] = tau[i] + z[0]
        return out

    return ctl


#: the grids searched (small: the study's point is the gap, not the last per cent)
TSMC_GRID = {"beta": (0.3, 0.6, 1.0), "k": (0.3, 0.6, 1.0, 1.5), "phi": (0.2, 0.5, 1.0), "pq": (1.4, 1.7)}
MPC_GRID = ((1e4, 0.0, 1e-2), (1e4, 1e2, 1e-2), (3e4, 1e3, 1e-2), (1e5, 1e3, 1e-2), (3e3, 1e2, 1e-2))


def study(seeds: list[int], n_samples: int = 400, quick: bool = False) -> dict:
    ax = Axes.paper()
    draws = {s: np.random.default_rng(s).normal(0.0, SIGMA, (n_samples, 2)) for s in seeds}
    d = TSMC_DEFAULTS
    base = tsmc(ax, d["beta"][0], d["k"][0], d["phi"][0], d["p_over_q"])

    def over(ctl: Controller, du: float | None) -> list[float]:
        return [simulate(ax, ctl, draws[s], du) for s in seeds]

    rows: dict[str, list[float]] = {
        "TSMC, no bound (the baseline)": over(base, None),
        "TSMC, the bound": over(base, DU),
    }
    tune_seed = seeds[:1]
    grid = list(itertools.product(*TSMC_GRID.values()))
    if quick:
        grid = grid[:: max(1, len(grid) // 6)]
    best_t = min(grid, key=lambda g: np.mean([simulate(ax, tsmc(ax, *g), draws[s], DU) for s in tune_seed]))
    rows[f"TSMC retuned for the bound (beta {best_t[0]}, k {best_t[1]}, phi {best_t[2]}, p/q {best_t[3]})"] = over(
        tsmc(ax, *best_t), DU
    )
    mgrid = MPC_GRID[:2] if quick else MPC_GRID
    iters = 150 if quick else 400
    def bounded_mpc(w: tuple[float, float, float]) -> Controller:
        return constrained_mpc(ax, w[0], w[1], w[2], iters=iters)

    best_m = min(mgrid, key=lambda w: np.mean([simulate(ax, bounded_mpc(w), draws[s], DU) for s in tune_seed]))
    rows[f"constrained MPC, the bound (q_p {best_m[0]:g}, q_v {best_m[1]:g}, r {best_m[2]:g})"] = over(
        bounded_mpc(best_m), DU
    )
    return {"seeds": seeds, "rows": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m auvmpc.slewstudy", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=3, help="current draws (seeds 1..N; default 3)")
    ap.add_argument("--samples", type=int, default=400, help="0.5 s samples per run (default 400: 200 s)")
    ap.add_argument("--quick", action="store_true", help="small grids (a test)")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.samples < 20:
        ap.error("--seeds >= 1 and --samples >= 20")
    res = study(list(range(1, args.seeds + 1)), args.samples, args.quick)
    ref = float(np.mean(res["rows"]["TSMC, no bound (the baseline)"]))
    print(f"reduced surge/sway model, the paper's random current, {args.samples * TS:g} s, seeds {res['seeds']}")
    print(f"mean position error over the second half, m (bound: {DU:g} N per {TS:g} s sample)")
    for label, vals in res["rows"].items():
        mean = float(np.mean(vals))
        print(f"  {label:<72} {mean:.4f}  ({' '.join(f'{v:.4f}' for v in vals)})  x{mean / ref:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
