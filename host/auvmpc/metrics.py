"""Metrics of one run (paper Tables 2-4 and more).

The paper's metric: e(t) = ||p(t) - p_d(t)||_2, its max / min / mean over
t >= metric_start (20 s). Also RMS, per-axis errors (angles wrapped), control
effort, hard-constraint violations, QP status counts and iterations. Timing
(solve-time percentiles, wall time) is kept apart because it is not
reproducible bit for bit.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from .trajectories import wrap_pi

AXES = ("x", "y", "z", "theta", "psi")
#: Paper Tables 2-4: max / min / mean position error after 20 s (m).
PAPER_TABLES: dict[str, dict[str, tuple[float, float, float]]] = {
    "paper-none": {
        "dlmpc": (0.0253, 0.0133, 0.0253),
        "mpc": (0.0943, 0.0697, 0.0783),
        "tsmc": (0.0361, 0.0151, 0.0271),
    },
    "paper-current": {
        "dlmpc": (0.3353, 0.1255, 0.2201),
        "mpc": (0.9855, 0.0897, 0.3258),
        "tsmc": (1.0724, 0.0292, 0.3519),
    },
    "paper-random": {
        "dlmpc": (0.2454, 0.0183, 0.1398),
        "mpc": (0.3910, 0.2112, 0.3019),
        "tsmc": (0.4501, 0.2330, 0.3423),
    },
}


def tracking_errors(eta: np.ndarray, eta_d: np.ndarray) -> np.ndarray:
    """Per-axis error eta - eta_d, angles wrapped, shape (n, 5)."""
    err = eta - eta_d
    err[:, 3:] = wrap_pi(err[:, 3:])
    return err


def _f(x) -> float:
    return float(x)


def compute(
    log: dict[str, np.ndarray], metric_start: float, limits: dict[str, np.ndarray], infos: dict[str, list]
) -> dict[str, Any]:
    """Metrics of a run log (see sil.run for the arrays)."""
    t = log["t"]
    err = tracking_errors(log["eta"], log["eta_d"])
    pos = np.linalg.norm(err[:, :3], axis=1)
    sel = t >= metric_start - 1e-9
    e = pos[sel]
    out: dict[str, Any] = {
        "position_error": {
            "max": _f(e.max()),
            "min": _f(e.min()),
            "mean": _f(e.mean()),
            "rms": _f(np.sqrt(np.mean(e * e))),
            "final": _f(pos[-1]),
        },
        "axis_error": {
            a: {
                "mean_abs": _f(np.mean(np.abs(err[sel, i]))),
                "rms": _f(np.sqrt(np.mean(err[sel, i] ** 2))),
                "max_abs": _f(np.max(np.abs(err[sel, i]))),
            }
            for i, a in enumerate(AXES)
        },
    }
    tau = log["tau_samples"]
    ts = float(log["ts"])
    dtau = np.diff(np.vstack([np.zeros(5), tau]), axis=0)
    out["control_effort"] = {
        "integral_tau_sq": [_f(x) for x in (tau**2).sum(axis=0) * ts],
        "mean_abs_tau": [_f(x) for x in np.abs(tau).mean(axis=0)],
        "total_variation": [_f(x) for x in np.abs(dtau).sum(axis=0)],
        # what the controller asks of the actuator's slew, per sample (the designed MPC's bound: 50 N)
        "increment_p95": [_f(x) for x in np.percentile(np.abs(dtau), 95, axis=0)],
        "increment_max": [_f(x) for x in np.abs(dtau).max(axis=0)],
    }
    # Hard constraints: tau amplitude for everyone; the MPC's own input bounds when it has them.
    viol: dict[str, int] = {}
    tol = limits.get("tol", 1e-6)
    viol["tau_amplitude"] = int(np.sum(np.abs(tau) > limits["tau_max"] * (1 + tol) + tol))
    if "dtau_max" in limits:
        viol["tau_increment"] = int(np.sum(np.abs(dtau) > limits["dtau_max"] * (1 + tol) + tol))
    nu_cmd = log.get("nu_cmd_samples")
    if nu_cmd is not None and "nu_max" in limits:
        dnu = np.diff(np.vstack([np.zeros(5), nu_cmd]), axis=0)
        viol["nu_cmd_amplitude"] = int(np.sum(np.abs(nu_cmd) > limits["nu_max"] * (1 + tol) + tol))
        viol["nu_cmd_increment"] = int(np.sum(np.abs(dnu) > limits["dnu_max"] * (1 + tol) + tol))
    viol["total"] = int(sum(viol.values()))
    out["hard_constraint_violations"] = viol
    qp: dict[str, Any] = {}
    for loop, items in infos.items():
        if not items:
            continue
        iters = np.array([i.iterations for i in items])
        qp[loop] = {
            "status": dict(sorted(Counter(i.status for i in items).items())),
            "iterations_mean": _f(iters.mean()),
            "iterations_max": int(iters.max()),
            "held": int(sum(bool(i.held) for i in items)),
            # degradation (docs/mpc.md): samples in the fallback, longest run of failed solves
            "fallback": int(sum(bool(getattr(i, "fallback", False)) for i in items)),
            "failed_run_max": int(max(int(getattr(i, "n_failed", 0)) for i in items)),
            "slack_max": _f(max(i.slack for i in items)),
        }
    out["qp"] = qp
    return out


def timing(solve_times: np.ndarray, wall: float) -> dict[str, float]:
    """Solve-time percentiles (ms per controller step) and the run's wall time (s)."""
    st = np.asarray(solve_times) * 1e3
    return {
        "step_ms_p50": _f(np.percentile(st, 50)),
        "step_ms_p90": _f(np.percentile(st, 90)),
        "step_ms_p99": _f(np.percentile(st, 99)),
        "step_ms_max": _f(st.max()),
        "wall_s": _f(wall),
    }
