"""Figures of one HIL run: the figures of ``auvmpc sil --plot`` (auvmpc.plots), drawn from a HilResult.

auvmpc.plots draws RunResults (a log with t, eta, eta_d, nu, t_samples,
tau_samples, current; a config with mode, current_told, metric_start and the
loops' settings). A HIL run logs the same keys; its constraint lines are the
bounds the firmware was given: the MPC_I_UMIN_* / MPC_I_UMAX_* (tau) and
MPC_O_UMIN_* / MPC_O_UMAX_* (velocity command) parameters of the run's config,
not the host's defaults. The firmware's velocity command and the current it
used are not in the lockstep log (target posix/qemu), so the attitude-velocity
figure shows the velocities with their bounds only; target sil (auvmpc.sil
underneath) logs both and they are drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from auvmpc.plots import plot_runs
from auvmpc.sil import RunResult

from .fwview import INNER_AXES as _INNER_AX
from .fwview import OUTER_AXES as _OUTER_AX
from .runner import HilResult


def loop_bounds(params: dict[str, float]) -> dict[str, dict[str, list[float]]]:
    """The loops' input bounds the firmware ran with, from its parameters: {"inner"|"outer": {u_min, u_max}}."""
    out: dict[str, dict[str, list[float]]] = {}
    for loop, pfx, axes in (("inner", "MPC_I_", _INNER_AX), ("outer", "MPC_O_", _OUTER_AX)):
        if all(f"{pfx}UMIN_{a}" in params and f"{pfx}UMAX_{a}" in params for a in axes):
            out[loop] = {"u_min": [float(params[f"{pfx}UMIN_{a}"]) for a in axes],
                         "u_max": [float(params[f"{pfx}UMAX_{a}"]) for a in axes]}
    return out


def as_run_result(r: HilResult) -> RunResult:
    """The HIL run as the RunResult auvmpc.plots draws (the log is shared, not copied)."""
    cfg: dict[str, Any] = {
        "mode": r.config.get("mode"),
        "current_told": r.config.get("current_told", False),
        "metric_start": r.config.get("metric_start", 0.0),
        "settings": loop_bounds(r.config.get("parameters", {})),
    }
    return RunResult(scenario=r.scenario, controller=f"dlmpc, HIL {r.config['target']}", config=cfg,
                     log=r.log, metrics=r.metrics or {})


def plot_hil(r: HilResult, out_dir: str | Path, prefix: str | None = None) -> list[Path]:
    """Write the figures of auvmpc.plots.plot_runs for a HIL run (a partial one too: what was simulated);
    returns the paths, none when not one control step was logged."""
    if len(r.log.get("t_samples", ())) == 0 or len(r.log.get("t", ())) < 2:
        return []
    return plot_runs([as_run_result(r)], out_dir, prefix=prefix or f"{r.scenario}-hil-{r.config['target']}")
