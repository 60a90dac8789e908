"""In-process software-in-the-loop: the plant, a disturbance and a controller.

The controller samples the plant every ``ts`` (eta and nu as they are, or as
the scenario's ``[navigation]`` source gives them: auvmpc.navigation); its
tau is held over the sample while the plant integrates with RK4 at ``dt``.
The loop is auvmpc.simcore's, shared with hil_sim (the controller there is a
firmware). With the thruster option (``thrusters=T``) the firmware's chain sits
between controller and plant, as in a HIL run: tau -> allocation, inverse
curve, quantization to RawCommand counts (auvmpc.thrusters, the C library in
the controller's precision), then rotors with a first-order lag T and the
curve and geometry back to the tau the plant gets. The current is drawn up front from the seed, so a run is a pure
function of (scenario, controller, precision, mode, seed, duration).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import metrics as mt
from . import tuning
from .controllers import ConfigError, make_controller
from .scenarios import Scenario, ScenarioError
from .simcore import (
    TS_F32_TOL,
    EstimatingBackend,
    InProcessBackend,
    LoopSpec,
    Progress,
    control_ratio,
    sample_count,
    simulate,
)


@dataclass
class RunResult:
    """Logs, metrics (reproducible) and timing (not) of one run."""

    scenario: str
    controller: str
    config: dict[str, Any]
    log: dict[str, np.ndarray]
    metrics: dict[str, Any]
    timing: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "controller": self.controller,
            "config": self.config,
            "metrics": self.metrics,
        }


def controller_config(scn: Scenario, name: str, mode: str | None) -> dict[str, Any]:
    """The settings a controller gets: host tuning, then the scenario's table, then --mode."""
    if name in ("dlmpc", "mpc"):
        cfg = tuning.settings_for(mode, scn.controller_settings[name])
        if cfg.get("current_persistence") == tuning.AUTO:
            from .native import Controller

            ts = cfg.get("ts")
            if not (isinstance(ts, (int, float)) and math.isfinite(ts) and ts > 0):
                ts = Controller.default_settings("double")["ts"]  # a bad ts is reported by the build
            cfg["current_persistence"] = scn.disturbance.persistence(float(ts))
        return cfg
    return dict(scn.controller_settings.get(name, {}))


def build_controller(scn: Scenario, name: str, precision: str = "double", mode: str | None = None):
    """Instantiate a controller for a scenario; bad settings raise ScenarioError naming the file."""
    cfg = controller_config(scn, name, mode)
    try:
        ctl = make_controller(name, cfg, scn.controller_model(), precision)
        if name == "tsmc" and scn.vehicle != "paper":
            # every controller has the same tau limits: the designed MPC's inner.u_max (the paper's
            # convention, the C default there); another vehicle's scenario gives them
            u_max = controller_config(scn, "dlmpc", mode).get("inner", {}).get("u_max")
            if u_max is not None:
                ctl.tau_max = np.asarray(u_max, dtype=float)
        return ctl, cfg
    except ConfigError as exc:
        if name not in ("dlmpc", "mpc", "tsmc"):
            raise
        raise ScenarioError(f"{scn.source}: [controller.{name}] {exc}") from None
    except ImportError:
        raise
    except ValueError as exc:
        raise ScenarioError(f"{scn.source}: [controller.{name}] {exc}") from None
    except RuntimeError as exc:  # AuvmpcError: the C library rejected the settings
        hint = ""
        if "DIMENSION" in str(exc):
            hint = " (a horizon np/nc is above the library's compile-time maximum or nc > np)"
        raise ScenarioError(
            f"{scn.source}: [controller.{name}] settings rejected by the C library: {exc}{hint}"
        ) from None


def check_duration(scn: Scenario, duration: float) -> None:
    """A ScenarioError unless the run lasts a positive time beyond the scenario's metric_start."""
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"--duration: expected a positive number of seconds, got {duration!r}")
    if duration <= scn.metric_start:
        raise ScenarioError(
            f"--duration: {duration:g} s leaves nothing to measure: errors count from "
            f"metric_start = {scn.metric_start:g} s ({scn.source})"
        )


def run(
    scn: Scenario,
    controller: str,
    precision: str = "double",
    seed: int | None = None,
    duration: float | None = None,
    mode: str | None = None,
    told: bool | None = None,
    thrusters: float | None = None,
    progress: Progress | None = None,
    estimate: bool | None = None,
    increment_bound: bool = False,
) -> RunResult:
    """Simulate one scenario with one controller; returns logs and metrics.

    The loop is auvmpc.simcore's (simulate) with the controller in process
    (InProcessBackend); its log is simcore.RunLog's.

    thrusters: None (tau goes straight into the plant) or the rotors' time
        constant in s (>= 0): the thruster option. The log then also has
        ``cmd`` (per plant step), ``cmd_samples`` and ``tau_cmd_samples`` (what
        the quantized commands produce), and ``tau`` is what the rotors give.
    progress: optional ``(done, total)`` called after each control step (a progress bar).
    estimate: the controller is given the state estimator's estimate (simcore.EstimatingBackend,
        docs/estimator.md) instead of the navigation; None: the designed MPC with a scenario's
        [navigation] table (what the firmware does), the baselines only when asked.
    increment_bound: a baseline (mpc, tsmc) gets the designed MPC's hard bound on the tau
        increment per sample (its ``inner.du_max`` for the scenario), so that all three drive
        the same actuator (docs/baselines.md); the designed MPC always has it.
    """
    seed = scn.seed if seed is None else int(seed)
    duration = scn.duration if duration is None else float(duration)
    check_duration(scn, duration)
    told = scn.disturbance.told if told is None else bool(told)
    if controller != "dlmpc":
        told = False  # the baselines (docs/baselines.md) have no current input
    ctl, cfg = build_controller(scn, controller, precision, mode)
    if increment_bound and controller != "dlmpc":
        ctl.set_increment_bound(increment_bound_of(scn, mode))
    backend = InProcessBackend(ctl, controller)
    if estimate is None:
        estimate = scn.navigation is not None and controller == "dlmpc"
    est_cfg = None
    if estimate:
        backend, est_cfg = estimating_backend(scn, backend, precision)
    sub = control_ratio(scn, backend.ts, rel_tol=TS_F32_TOL if precision == "float" else 0.0)
    thr = None
    if thrusters is None and scn.faults:
        thrusters = 0.1  # thruster faults need the thrusters in the loop (docs/thrusters.md)
    tau_max0 = np.array(ctl.tau_max, dtype=float)
    if thrusters is not None:
        from .thrusters import Thrusters, input_bounds_follow, roll_row_of

        try:
            thr = Thrusters(precision, thrusters, vehicle=scn.vehicle, faults=scn.faults, roll_row=roll_row_of(scn))
        except ValueError as exc:
            raise ScenarioError(f"--thrusters: {exc}") from None
        thr.on_limits = input_bounds_follow(ctl)
    n_samples = sample_count(duration, backend.ts)
    spec = LoopSpec(scn=scn, n_samples=n_samples, sub=sub, told=told, traj=scn.trajectory, thrusters=thr, seed=seed)
    wall0 = time.perf_counter()
    out = simulate(spec, backend, progress)
    wall = time.perf_counter() - wall0
    if est_cfg is not None:
        assert isinstance(backend, EstimatingBackend)
        out.log.update(backend.log_entries(out.log["t_samples"]))
    ctl.tau_max = tau_max0  # the metrics' limits are the healthy vehicle's
    # with thruster faults the errors count from the first fault on (docs/thrusters.md)
    start = max([scn.metric_start] + [f.at for f in scn.faults[:1]])
    m = mt.compute(out.log, start, _limits(ctl, precision), out.stats)
    config = {
        "precision": precision,
        "seed": seed,
        "duration": n_samples * backend.ts,
        "ts": backend.ts,
        "plant_dt": scn.dt,
        "current_told": told,
        "mode": mode_of(ctl),
        "increment_bound": increment_bound_of(scn, mode) if controller == "dlmpc" else _list(
            getattr(ctl, "tau_du_max", None)),
        "metric_start": start,
        "settings": _effective_settings(ctl, cfg),
    }
    if scn.navigation is not None:
        from .navigation import describe

        config["navigation"] = describe(scn.navigation, scn.dt)
    if est_cfg is not None:
        config["estimator"] = est_cfg
    if thr is not None:
        thr_cfg: dict[str, Any] = {"time_constant": thr.time_constant, "quantization_step_N": thr.quantization_step()}
        if scn.faults:
            thr_cfg["faults"] = [vars(f) for f in scn.faults]
            thr_cfg["detected"] = list(thr.events)
            thr_cfg["safe_state"] = thr.safe_state
        config["thrusters"] = thr_cfg
    if scn.vehicle != "paper":
        config["vehicle"] = scn.vehicle
    return RunResult(scenario=scn.name, controller=controller, config=config, log=out.log, metrics=m,
                     timing=mt.timing(out.solve, wall))


def increment_bound_of(scn: Scenario, mode: str | None) -> list[float]:
    """The designed MPC's bound on the tau increment per sample for a scenario (inner.du_max)."""
    du = controller_config(scn, "dlmpc", mode).get("inner", {}).get("du_max")
    if du is None:
        from .native import Controller

        du = Controller.default_settings("double")["inner"]["du_max"]
    return [float(v) for v in du]


def _list(v) -> list[float] | None:
    return None if v is None else [float(x) for x in v]


def estimating_backend(scn: Scenario, backend: InProcessBackend, precision: str):
    """backend behind the state estimator configured for the scenario's navigation (its figures;
    the scenario's controller vehicle); returns it and the configuration (for the run's config)."""
    from .native import Estimator
    from .navigation import estimator_config
    from .simcore import EstimatingBackend

    cfg, lat_us = estimator_config(scn.navigation, scn.dt)
    est = Estimator(precision, cfg, dict(scn.controller_vehicle or {}))
    return EstimatingBackend(backend, est, lat_us), {**est.config, "latency": lat_us * 1e-6}


def mode_of(ctl: Any) -> str | None:
    """The outer loop's prediction mode of a C controller (dlmpc, mpc); None for tsmc."""
    native = getattr(ctl, "ctl", None)
    return None if native is None else str(native.settings["outer"]["mode"])


def _effective_settings(ctl, cfg: dict[str, Any]) -> dict[str, Any]:
    """What the controller ran with: the C settings in force (dlmpc, mpc) or the TSMC gains."""
    native = getattr(ctl, "ctl", None)
    if native is not None:
        return native.settings
    return {
        "ts": ctl.ts,
        "beta": list(map(float, ctl.beta)),
        "p_over_q": ctl.pq,
        "k": list(map(float, ctl.k)),
        "phi": list(map(float, ctl.phi)),
    }


def _limits(ctl, precision: str) -> dict[str, np.ndarray]:
    tol = 1e-4 if precision == "float" else 1e-6
    lim: dict[str, Any] = {"tau_max": np.asarray(ctl.tau_max, dtype=float), "tol": tol}
    settings = getattr(getattr(ctl, "ctl", None), "settings", None)
    if settings is not None:
        lim["nu_max"] = np.maximum(np.abs(settings["outer"]["u_max"]), np.abs(settings["outer"]["u_min"]))
        lim["dnu_max"] = np.asarray(settings["outer"]["du_max"], dtype=float)
        if getattr(ctl, "name", "") == "dlmpc":
            lim["dtau_max"] = np.asarray(settings["inner"]["du_max"], dtype=float)
    if getattr(ctl, "tau_du_max", None) is not None:  # a baseline given the increment bound
        lim["dtau_max"] = np.asarray(ctl.tau_du_max, dtype=float)
    return lim
