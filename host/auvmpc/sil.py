"""In-process software-in-the-loop: the plant, a disturbance and a controller.

The controller samples the plant every ``ts`` (eta and nu as they are, or as
the scenario's ``[navigation]`` source gives them: auvmpc.navigation); its tau is held over the sample while the plant integrates with RK4 at
``dt``. With the thruster option (``thrusters=T``) the firmware's chain sits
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
from .plant import NDOF, Plant
from .scenarios import Scenario, ScenarioError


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
        return make_controller(name, cfg, scn.controller_vehicle, precision), cfg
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


def run(
    scn: Scenario,
    controller: str,
    precision: str = "double",
    seed: int | None = None,
    duration: float | None = None,
    mode: str | None = None,
    told: bool | None = None,
    thrusters: float | None = None,
    measure=None,
    progress=None,
) -> RunResult:
    """Simulate one scenario with one controller; returns logs and metrics.

    thrusters: None (tau goes straight into the plant) or the rotors' time
        constant in s (>= 0): the thruster option. The log then also has
        ``cmd`` (per plant step), ``cmd_samples`` and ``tau_cmd_samples`` (what
        the quantized commands produce), and ``tau`` is what the rotors give.
    measure: optional ``(eta, nu, current) -> (eta, nu, current)`` applied to
        what the controller sees (hil_sim's reference: the rounding of the
        navigation messages); the plant is not affected.
    progress: optional ``(done, total)`` called after each control step (a progress bar).
    """
    seed = scn.seed if seed is None else int(seed)
    duration = scn.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"--duration: expected a positive number of seconds, got {duration!r}")
    if duration <= scn.metric_start:
        raise ScenarioError(
            f"--duration: {duration:g} s leaves nothing to measure: errors count from "
            f"metric_start = {scn.metric_start:g} s ({scn.source})"
        )
    told = scn.disturbance.told if told is None else bool(told)
    if controller != "dlmpc":
        told = False  # the baselines (docs/baselines.md) have no current input
    ctl, cfg = build_controller(scn, controller, precision, mode)
    ts = float(ctl.ts)
    ratio = ts / scn.dt
    sub = round(ratio)
    if sub < 1 or abs(ratio - sub) > 1e-9:
        raise ScenarioError(
            f"{scn.source}: controller period ts = {ts} s is not a whole multiple of plant.dt = {scn.dt} s"
        )
    n_samples = math.floor(duration / ts + 1e-9)
    n_steps = n_samples * sub
    current = scn.disturbance.realize(n_steps + 1, scn.dt, seed)
    plant = Plant(params=scn.plant, dt=scn.dt, state=np.concatenate([scn.eta0, scn.nu0]))
    traj = scn.trajectory
    nav = scn.navigation.realize(n_steps, seed) if scn.navigation is not None else None
    # The reference starts from the vehicle's pose as the controller is told it (noise-free: the
    # pose at the start command, as the firmware's MISSION_START takes it).
    eta_start = scn.eta0 if measure is None else measure(scn.eta0.copy(), scn.nu0.copy(), None)[0]
    traj.start(np.asarray(eta_start, dtype=float))
    n_ref = int(getattr(ctl, "np", 1))
    thr = None
    if thrusters is not None:
        from .thrusters import NTHR, Thrusters

        try:
            thr = Thrusters(precision, thrusters)
        except ValueError as exc:
            raise ScenarioError(f"--thrusters: {exc}") from None

    log = {
        "t": np.zeros(n_steps + 1),
        "eta": np.zeros((n_steps + 1, NDOF)),
        "nu": np.zeros((n_steps + 1, NDOF)),
        "eta_d": np.zeros((n_steps + 1, NDOF)),
        "tau": np.zeros((n_steps + 1, NDOF)),
        "current": current.values[: n_steps + 1].copy(),
        "t_samples": np.arange(n_samples) * ts,
        "tau_samples": np.zeros((n_samples, NDOF)),
        "nu_cmd_samples": np.zeros((n_samples, NDOF)),
        "current_used_samples": np.zeros((n_samples, 3)),
        "ts": np.array(ts),
    }
    if thr is not None:
        log["cmd"] = np.zeros((n_steps + 1, NTHR), dtype=np.int16)
        log["cmd_samples"] = np.zeros((n_samples, NTHR), dtype=np.int16)
        log["tau_cmd_samples"] = np.zeros((n_samples, NDOF))
    infos: dict[str, list] = {"outer": [], "inner": []}
    solve = np.zeros(n_samples)
    has_cmd = False
    has_current = False
    ctl.reset()
    tau = np.zeros(NDOF)
    wall0 = time.perf_counter()
    for k in range(n_samples):
        step0 = k * sub
        t = step0 * scn.dt
        eta, nu = plant.eta.copy(), plant.nu.copy()
        if nav is not None:
            nav.record(step0, eta, nu)
            eta, nu = nav.seen(step0)
        cur = current.at_step(step0) if told else None
        if measure is not None:
            eta, nu, cur = measure(eta, nu, cur)
        traj.update(t, eta, ts, n_ref)
        c0 = time.perf_counter()
        out = ctl.step(t, eta, nu, traj, cur)
        solve[k] = time.perf_counter() - c0
        tau = np.asarray(out.tau, dtype=float)
        if not np.isfinite(tau).all():
            raise RuntimeError(f"{controller}: non-finite tau at t = {t} s")
        log["tau_samples"][k] = tau
        if out.nu_cmd is not None:
            has_cmd = True
            log["nu_cmd_samples"][k] = out.nu_cmd
        if out.current is not None:
            has_current = True
            log["current_used_samples"][k] = out.current
        for loop in ("outer", "inner"):
            info = getattr(out, loop)
            if info is not None:
                infos[loop].append(info)
        tau_plant = tau
        if thr is not None:
            cmd = thr.command(tau)
            log["cmd_samples"][k] = cmd
            log["tau_cmd_samples"][k] = thr.tau_of(thr.thrust_of(cmd))
        for j in range(sub):
            i = step0 + j
            log["t"][i] = i * scn.dt
            log["eta"][i] = plant.eta
            log["nu"][i] = plant.nu
            log["eta_d"][i] = traj.eta(i * scn.dt)
            if thr is not None:
                tau_plant = thr.step(cmd, scn.dt)
                log["cmd"][i] = cmd
            log["tau"][i] = tau_plant
            plant.step(tau_plant, current.at_step(i))
            if nav is not None and j + 1 < sub:
                nav.record(i + 1, plant.eta, plant.nu)
        if progress is not None:
            progress(k + 1, n_samples)
    i = n_steps
    log["t"][i], log["eta"][i], log["nu"][i] = i * scn.dt, plant.eta, plant.nu
    log["eta_d"][i], log["tau"][i] = traj.eta(i * scn.dt), tau_plant
    if thr is not None:
        log["cmd"][i] = log["cmd"][i - 1]
    wall = time.perf_counter() - wall0
    if not has_cmd:
        del log["nu_cmd_samples"]
    if not has_current:
        del log["current_used_samples"]
    limits = _limits(ctl, precision)
    m = mt.compute(log, scn.metric_start, limits, infos)
    config = {
        "precision": precision,
        "seed": seed,
        "duration": n_samples * ts,
        "ts": ts,
        "plant_dt": scn.dt,
        "current_told": told,
        "mode": _mode_of(ctl),
        "metric_start": scn.metric_start,
        "settings": _effective_settings(ctl, cfg),
    }
    if nav is not None:
        from .navigation import describe

        config["navigation"] = describe(scn.navigation, scn.dt)
    if thr is not None:
        config["thrusters"] = {"time_constant": thr.time_constant, "quantization_step_N": thr.quantization_step()}
    return RunResult(
        scenario=scn.name,
        controller=controller,
        config=config,
        log=log,
        metrics=m,
        timing=mt.timing(solve, wall),
    )


def _mode_of(ctl) -> str | None:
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
    return lim
