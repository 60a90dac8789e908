"""One HIL run: the host plant against a firmware target in lockstep.

Per plant step i (t = i dt), the lockstep of docs/design.md:

1. when the scenario tells the controller the current: AUVMPC_WATER_CURRENT
   with the current of this step (what a DVL's water track would give);
2. ODOMETRY with time_usec = t (NED pose, body velocity, rates);
3. wait for the RawCommand that answers it (a timeout names the step);
4. the commands drive the rotors (first-order lag), the curve and the
   geometry give tau (auvmpc.thrusters), the plant integrates one dt;
5. the ESCs report (esc.Status, NodeStatus) on the simulation clock.

The loop is auvmpc.simcore's (the one SIL runs too); the firmware is its
controller back end (:class:`FirmwareBackend`). Target ``sil`` is the
reference HIL is compared with: the same loop with the in-process controller
and the thruster chain (the same allocation, curve, quantization and rotor
lag), the controller in the firmware's precision and given what the firmware
is given: the parameters as float32 (settings and spiral), and eta, nu and the
current as the firmware decodes them from ODOMETRY and AUVMPC_WATER_CURRENT
(hil_sim.fwview: the parameter map and the decode come from the firmware's C).

Before the loop: the scenario's controller settings, reference and current
policy go into the firmware as parameters (a spiral) or as parameters and a
mission (waypoints, a station: uploaded with the MAVLink mission protocol);
one ODOMETRY at t = 1 us makes the navigation valid, arm and MISSION_START
start the reference there (a path from the pose of that ODOMETRY), and the
loop's first ODOMETRY (t = 0) restarts the firmware's schedule on the
simulation clock (docs/hil.md explains why the 1 us). The firmware and the
host compute the reference with the same C module (auvmpc/reference.h); the
host's copy (in the firmware's precision, fed what the firmware is fed) is
the logged reference and target ``sil``'s.

With a ``[navigation]`` table, ODOMETRY carries what the navigation source
gives at that step (auvmpc.navigation: noisy, at its rate, late), still with
time_usec = the simulation time of the step (the lockstep clock).
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from auvmpc import metrics as mt
from auvmpc import sil as host_sil
from auvmpc.navigation import describe as _nav_describe
from auvmpc.scenarios import Scenario, ScenarioError
from auvmpc.simcore import (
    Command,
    InProcessBackend,
    LoopOutcome,
    LoopSpec,
    Measurement,
    RunStopped,
    TS_F32_TOL,
    control_ratio,
    sample_count,
    simulate,
)
from auvmpc.thrusters import Thrusters, input_bounds_follow, roll_row_of
from auvmpc.trajectories import Spiral

from . import targets
from .errors import HilError
from .fwview import (
    _f32,
    firmware_mission,
    firmware_parameters,
    estimator_of_parameters,
    navigation_seen,
    odometry_msg,
    roll_seen,
    reference_scenario,
    reference_trajectory,
)

#: The targets' names (hil_sim.targets: one table of how each is built and started).
TARGETS = tuple(targets.TARGETS)


@dataclass
class HilConfig:
    """How to run: target, firmware, thruster lag, rates and timeouts."""

    target: str = "posix"
    firmware: str | None = None
    duration: float | None = None
    thruster_time_constant: float = 0.1
    esc_status_hz: float = 2.0
    step_timeout: float = 2.0
    # ODOMETRY on every n-th plant step (1: every step). Between two, the
    # plant runs on the commands of the last RawCommand, which is what the
    # firmware would answer anyway (tau is held between control steps), so
    # the commands are the same; a slow link (QEMU's one-byte UARTs) then
    # carries a tenth of the bytes. n must divide ts / plant.dt.
    odometry_every: int = 1
    tlog: str | None = None
    gcs: str | None = None
    # of the firmware (posix: float build/posix/auvmpc-fw, double
    # build/hil/auvmpc-fw-double), the vehicle-side thruster chain and the reference
    precision: str = "float"


@dataclass
class HilResult:
    """Logs, metrics and link statistics of a (possibly partial) run."""

    scenario: str
    config: dict[str, Any]
    log: dict[str, np.ndarray]
    metrics: dict[str, Any] | None
    link: dict[str, Any]
    timing: dict[str, float]
    error: str | None = None
    error_kind: str | None = None
    steps_done: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "controller": "dlmpc",
            "config": self.config,
            "metrics": self.metrics,
            "link": self.link,
            "timing": self.timing,
            "error": self.error,
            "error_kind": self.error_kind,
            "steps_done": self.steps_done,
        }


class _Link:
    """A firmware target with its two connections, set up for a scenario."""

    def __init__(self, cfg: HilConfig, vehicle: int = 0):
        """vehicle: the preset's index (auvmpc.vehicles); not the default one: the firmware is started
        once to store VEHICLE (read at start-up only), then again on that storage."""
        self.cfg = cfg
        self.last_odometry: tuple[int, list[float], list[float]] | None = None
        self._state: tempfile.TemporaryDirectory | None = None
        storage = None
        if vehicle:
            self._state = tempfile.TemporaryDirectory(prefix="hil_sim-vehicle-")
            storage = Path(self._state.name) / targets.get(cfg.target).storage_name
            self._connect(storage, tlog=None)
            try:
                _, types = self.read_params()
                self.set_param("VEHICLE", float(vehicle), types["VEHICLE"])
            finally:
                self.close()
        self._connect(storage, tlog=cfg.tlog)

    def _connect(self, storage: Path | None, tlog: str | None) -> None:
        from .canbus import CanEndpoint
        from .mav import MavEndpoint

        cfg = self.cfg
        self.target = targets.get(cfg.target).start(Path(cfg.firmware) if cfg.firmware else None,
                                                    storage=storage, precision=cfg.precision)
        try:
            self.mav = MavEndpoint(self.target.mavlink_port, tlog=tlog, gcs=cfg.gcs)
            self.can = CanEndpoint(self.target.can_port)
        except BaseException:
            self.target.stop()
            raise

    def alive(self) -> None:
        """Raise HilError when the firmware process is gone."""
        if self.target.exit_status() is not None:
            raise HilError(f"firmware {self.target.describe_exit()}", "firmware_exited")

    def watch(self) -> None:
        """While waiting for a RawCommand: alive(), and read MAVLink, so that telemetry (and --gcs
        forwarding) keeps flowing and a dropped MAVLink connection is seen at once."""
        self.alive()
        self.mav.pump(0.0)

    def close(self) -> None:
        for f in (self.can.close, self.mav.close, self.target.stop):
            try:
                f()
            except Exception:  # noqa: BLE001, S110 - closing what may be gone already
                pass

    def remove_state(self) -> None:
        """The vehicle's storage folder (after close())."""
        if self._state is not None:
            self._state.cleanup()
            self._state = None

    def read_params(self, timeout: float = 10.0) -> tuple[dict[str, float], dict[str, int]]:
        """Every parameter's value and MAV_PARAM_TYPE, by PARAM_REQUEST_LIST."""
        mav = self.mav
        mav.send(mav.mav.param_request_list_encode(1, 1))
        got: dict[str, float] = {}
        types: dict[str, int] = {}
        count = None
        end = time.monotonic() + timeout
        while count is None or len(got) < count:
            if time.monotonic() > end:
                raise HilError(f"parameter list incomplete after {timeout:g} s ({len(got)} of {count})", "timeout")
            for m in mav.pump(0.05):
                if m.get_type() == "PARAM_VALUE":
                    got[m.param_id] = float(m.param_value)
                    types[m.param_id] = int(m.param_type)
                    count = int(m.param_count)
            self.alive()
        return got, types

    def set_param(self, name: str, value: float, ptype: int) -> None:
        mav = self.mav
        mav.send(mav.mav.param_set_encode(1, 1, name.encode(), value, ptype))
        # The answer is the PARAM_VALUE of name with the value in force; another station's list or
        # set can bring a PARAM_VALUE of name first (the old value, or theirs): only a value that
        # differs from the one sent *and* the firmware's refusal text (or the deadline) is a refusal.
        refusal = f"{name}: refused"
        kept = None
        refused = False
        end = time.monotonic() + 3.0
        while True:
            try:
                m = mav.wait(lambda m: (m.get_type() == "PARAM_VALUE" and m.param_id == name)
                             or (m.get_type() == "STATUSTEXT" and m.text.startswith(refusal)),
                             max(0.05, end - time.monotonic()), f"PARAM_VALUE of {name}", self.alive)
            except HilError:
                if kept is None:
                    raise
                break
            if m.get_type() == "PARAM_VALUE":
                if _f32(m.param_value) == _f32(value):
                    return
                kept = m.param_value
                if refused:
                    break
            else:
                refused = True
                if kept is not None:
                    break
        texts = "; ".join(mav.statustext[-2:])
        raise HilError(f"firmware refused {name} = {value!r} (kept {kept!r}): {texts}", "setup")

    def odometry(self, t_us: int, eta: np.ndarray, nu: np.ndarray, roll: tuple[float, float] | None = None) -> None:
        """ODOMETRY of the 5-DOF pose; roll: (roll, roll rate) of a 6-DOF plant (else 0)."""
        mav = self.mav
        msg = odometry_msg(mav.mav, t_us, eta, nu, roll)
        self.can.discard_pending()  # the RawCommand waited for next answers this ODOMETRY
        self.last_odometry = (t_us, [float(x) for x in eta], [float(x) for x in nu])
        mav.send(msg)

    def water_current(self, t_us: int, v: np.ndarray) -> None:
        d = self.mav.mav
        self.mav.send(d.auvmpc_water_current_encode(t_us, float(v[0]), float(v[1]), float(v[2]), math.nan, 100))


# ------------------------------------------------------------------------ run


class FirmwareBackend:
    """A firmware target as auvmpc.simcore's controller back end: the lockstep of the module's text.

    reset() starts the target and sets it up (parameters, mission, arm, start); step() sends
    ODOMETRY (and the current, when told) on every ``odometry_every``-th plant step and returns
    the RawCommand that answers it; the ESCs report on the simulation clock in between."""

    name = "firmware"

    def __init__(self, cfg: HilConfig, scn: Scenario, params: dict[str, float], thr: Thrusters, ts: float,
                 n_ref: int, n_steps: int):
        self.cfg, self.scn, self.params, self.thr = cfg, scn, params, thr
        self.ts, self.n_ref, self.every = ts, n_ref, int(cfg.odometry_every)
        self.link: _Link | None = None
        self.counters0: dict[str, int] | None = None
        self.texts0 = 0
        self.esc: Any = None
        self.roundtrip = np.zeros(n_steps)
        self.link_stats: dict[str, Any] = {}

    def decode(self, eta: Any, nu: Any, current: Any, roll: Any = None) -> tuple[np.ndarray, np.ndarray, Any]:
        return navigation_seen(eta, nu, current, roll)

    def reset(self) -> None:
        from .esc import EscBank

        from auvmpc import vehicles

        self.link = _Link(self.cfg, vehicles.names().index(self.scn.vehicle))
        self.esc = EscBank(self.link.can, self.thr, self.cfg.esc_status_hz)
        _setup(self.link, self.params, self.scn)
        # the firmware's refusal counters before the loop: a timeout is then told apart from a refusal
        self.counters0 = _firmware_counters(self.link)
        self.texts0 = len(self.link.mav.statustext)

    def step(self, m: Measurement, traj: Any) -> Command | None:
        link = self.link
        assert link is not None
        if m.i % self.every != 0:
            self.esc.poll(m.t)
            return None
        t_us = round(m.t * 1e6)
        if m.current is not None:
            # what the controller uses at its step; fresh on the firmware's wall clock
            link.water_current(t_us, m.current)
        r0 = time.perf_counter()
        if m.roll is None:
            link.odometry(t_us, m.eta, m.nu)
        else:
            link.odometry(t_us, m.eta, m.nu, m.roll)
        # The ESCs report while the firmware computes (the MPC step on
        # control steps): their state is that of the end of the last step.
        self.esc.poll(m.t)
        cmd = np.array(link.can.wait_raw_command(self.cfg.step_timeout, m.i, link.watch), dtype=np.int16)
        self.roundtrip[m.i] = time.perf_counter() - r0
        link.mav.pump(0.0)
        if link.mav.invalid is not None:  # disarmed, mode switched or navigation lost
            raise HilError(f"run invalid: {link.mav.invalid}", "invalid_run", m.i)
        return Command(cmd=cmd)

    def stats(self) -> dict[str, list]:
        return {}  # the QP reports stay in the firmware (AUVMPC_MPC_STATUS)

    def explain(self, exc: RunStopped) -> RunStopped:
        if self.link is not None and exc.kind in ("connection", "timeout"):
            exc = _dead_firmware(self.link, exc)
        if self.link is not None and exc.kind == "timeout":
            exc = _refused_odometry(self.link, exc, self.counters0, self.texts0)
        return _with_fault_report(self.link, exc)

    def close(self, steps: int) -> None:
        if self.link is None:
            return
        try:
            self.link_stats = _link_stats(self.link, self.roundtrip[: max(steps, 1)], steps)
        finally:
            self.link.close()
            self.link.remove_state()


def run(scn: Scenario, cfg: HilConfig | None = None, progress: Callable[[int, int], None] | None = None) -> HilResult:
    """Run a scenario through a target; a HilError is caught into the result (partial log kept).

    The loop is auvmpc.simcore's: the firmware is a back end (FirmwareBackend); target ``sil`` is
    the in-process controller of the scenario as the firmware holds it, given what the firmware is
    given (the firmware's decode of ODOMETRY).

    progress: optional ``(done, total)`` called after each control step of the loop (a progress bar;
    as auvmpc.sil.run's), not during the set-up."""
    cfg = cfg or HilConfig()
    target = targets.get(cfg.target)  # ValueError naming the choices
    duration = scn.duration if cfg.duration is None else float(cfg.duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"duration: expected a positive number of seconds, got {duration!r}")
    told = bool(scn.disturbance.told)
    # The host controller of the same scenario: the source of the settings the firmware gets.
    if cfg.precision not in ("float", "double"):
        raise ValueError(f"precision: expected float or double, got {cfg.precision!r}")
    ctl, _ = host_sil.build_controller(scn, "dlmpc", cfg.precision)
    settings = ctl.ctl.settings
    from auvmpc.native import Controller

    params = firmware_parameters(scn, settings, Controller.default_settings(cfg.precision), told)
    check_parameters(scn, params)  # before a firmware starts: what it would refuse is bad input
    sub = control_ratio(scn, float(settings["ts"]), "ts", TS_F32_TOL)
    every = int(cfg.odometry_every)
    if every < 1 or sub % every != 0:
        raise ScenarioError(f"odometry_every: expected a divisor of ts / plant.dt = {sub}, got {cfg.odometry_every!r}")
    if not target.has_firmware:
        host_sil.check_duration(scn, duration)
    backend, traj, thr = _backend(scn, cfg, settings, params, duration)
    sub = control_ratio(scn, backend.ts, "ts", TS_F32_TOL)
    n_samples = sample_count(duration, backend.ts)
    # logged: a spiral's own samples (double); a path's flown reference (the host's copy of the
    # firmware's, the same C module fed what the firmware is fed)
    log_traj = scn.trajectory if isinstance(scn.trajectory, Spiral) else traj
    spec = LoopSpec(scn=scn, n_samples=n_samples, sub=sub, told=told, traj=traj, log_traj=log_traj,
                    thrusters=thr, commands_tau=True, check_plant=target.has_firmware)
    wall0 = time.perf_counter()
    out = simulate(spec, backend, progress)
    wall = time.perf_counter() - wall0
    return _result(scn, cfg, out, backend, thr, settings, params, n_samples, wall)


def _backend(scn: Scenario, cfg: HilConfig, settings: dict[str, Any], params: dict[str, float],
             duration: float) -> tuple[InProcessBackend | FirmwareBackend, Any, Thrusters]:
    """The target's back end, the reference as the controller computes it (the firmware's module in its
    precision, fed what the firmware is fed) and the vehicle-side thruster chain."""
    try:
        # the scenario's vehicle and thruster faults act on the vehicle side; the sil target's firmware
        # side (Thrusters.command) runs the firmware's detector, the firmware its own
        thr = Thrusters(cfg.precision, cfg.thruster_time_constant, vehicle=scn.vehicle, faults=scn.faults,
                        roll_row=roll_row_of(scn),
                        detect=bool(scn.faults) and not targets.get(cfg.target).has_firmware)
    except ValueError as exc:
        raise ScenarioError(f"--thrusters: {exc}") from None
    if not targets.get(cfg.target).has_firmware:
        ref = reference_scenario(scn, settings, cfg.precision)
        rctl, _ = host_sil.build_controller(ref, "dlmpc", cfg.precision)
        thr.on_limits = input_bounds_follow(rctl)  # as the firmware shrinks its MPC's input bounds
        backend: Any = InProcessBackend(rctl, "dlmpc", decode=navigation_seen, roll_view=roll_seen)
        est = estimator_of_parameters(params)
        if est is not None:  # the firmware's estimator (app_nav.c), configured as its parameters say
            from auvmpc.native import Estimator
            from auvmpc.simcore import EstimatingBackend

            backend = EstimatingBackend(backend, Estimator(cfg.precision, est[0]), est[1],
                                        every=int(cfg.odometry_every))
        return backend, ref.trajectory, thr
    ts = float(settings["ts"])
    n_steps = sample_count(duration, ts) * control_ratio(scn, ts, "ts", TS_F32_TOL)
    fw = FirmwareBackend(cfg, scn, params, thr, ts, int(settings["outer"]["np"]), n_steps)
    return fw, reference_trajectory(scn, cfg.precision), thr


def _result(scn: Scenario, cfg: HilConfig, out: LoopOutcome, backend: InProcessBackend | FirmwareBackend,
            thr: Thrusters, settings: dict[str, Any], params: dict[str, float], n_samples: int,
            wall: float) -> HilResult:
    """The HilResult of a loop's outcome: metrics (when the log reaches metric_start), config, timing."""
    log, done, error = out.log, out.steps_done, out.error
    metrics = None
    if len(log["t"]) > 1 and log["t"][-1] >= scn.metric_start and len(log["tau_samples"]) > 0:
        limits = {"tau_max": np.asarray(settings["inner"]["u_max"], dtype=float), "tol": 1e-3}
        metrics = mt.compute(log, scn.metric_start, limits, {})
    ts = backend.ts
    sim_s = done * scn.dt
    config: dict[str, Any] = {"target": cfg.target, "precision": cfg.precision}
    if isinstance(backend, InProcessBackend):
        config.update({"seed": scn.seed, "duration": n_samples * ts, "ts": ts, "plant_dt": scn.dt,
                       "current_told": bool(scn.disturbance.told),
                       "mode": host_sil.mode_of(backend.ctl), "metric_start": scn.metric_start,
                       "thrusters": {"time_constant": thr.time_constant, "esc_status_hz": None,
                                     "quantization_step_N": thr.quantization_step(), "vehicle": thr.vehicle},
                       "parameters": params})
        timing = {"wall_s": wall, "setup_s": 0.0, "loop_s": wall, "simulated_s": sim_s,
                  "real_time_factor": sim_s / wall if wall > 0 else math.inf}
        return HilResult(scenario=scn.name, config=config, log=log, metrics=metrics, link={}, timing=timing,
                         steps_done=done)
    link_stats = backend.link_stats
    config.update({
        "firmware": link_stats.get("firmware"), "seed": scn.seed, "duration": n_samples * ts, "ts": ts,
        "plant_dt": scn.dt, "current_told": bool(scn.disturbance.told), "mode": settings["outer"]["mode"],
        "metric_start": scn.metric_start, "odometry_every": int(cfg.odometry_every),
        "navigation": None if scn.navigation is None else _nav_describe(scn.navigation, scn.dt),
        "thrusters": {"time_constant": cfg.thruster_time_constant, "esc_status_hz": cfg.esc_status_hz,
                      "quantization_step_N": thr.quantization_step(), "vehicle": thr.vehicle},
        "parameters": params,
    })
    timing = {"wall_s": wall, "setup_s": out.setup_s, "loop_s": out.loop_s, "simulated_s": sim_s,
              "real_time_factor": sim_s / out.loop_s if out.loop_s > 0 else math.inf}
    return HilResult(scenario=scn.name, config=config, log=log, metrics=metrics, link=link_stats,
                     timing=timing, error=str(error) if error else None,
                     error_kind=error.kind if error else None, steps_done=done)


def _setup(link: _Link, params: dict[str, float], scn: Scenario) -> None:
    mav = link.mav
    # The parameter list proves the link (the boot HEARTBEAT went out before
    # we connected; the next one would be up to a second away).
    have, ptypes = link.read_params()
    for name in params:
        if name not in have:
            raise HilError(f"the firmware has no parameter {name}", "setup")
    for name, value in params.items():
        if _f32(have[name]) != _f32(value):
            link.set_param(name, value, ptypes[name])
    if params.get("TRAJ_SOURCE") == 1.0:
        _upload_mission(link, firmware_mission(scn))
    eta0, nu0 = scn.eta0, scn.nu0
    # Navigation valid at t = 1 us, so that arming is allowed; the RawCommand
    # answering it is consumed here.
    link.odometry(1, eta0, nu0)
    link.can.wait_raw_command(link.cfg.step_timeout, None, link.alive)
    if (r := mav.command(400, 1.0, alive=link.alive)) != 0:  # MAV_CMD_COMPONENT_ARM_DISARM
        raise HilError(f"arm refused (result {r}): {'; '.join(mav.statustext[-3:])}", "setup")
    if (r := mav.command(300, alive=link.alive)) != 0:  # MAV_CMD_MISSION_START
        raise HilError(f"trajectory start refused (result {r}): {'; '.join(mav.statustext[-3:])}", "setup")
    # Armed, navigation fresh and in the mode of the run (CIRCLE: the spiral; AUTO: the uploaded
    # mission, then POSHOLD at its end), else the run is invalid.
    from .mav import dialect as mav_dialect

    mission = params.get("TRAJ_SOURCE") == 1.0
    mav.expect_vehicle(mav_dialect.AUVMPC_MODE_AUTO if mission else mav_dialect.AUVMPC_MODE_CIRCLE, mission=mission)


def _upload_mission(link: _Link, items: list[tuple[int, int, float, float]]) -> None:
    """The MAVLink mission protocol: MISSION_COUNT, a MISSION_ITEM_INT per MISSION_REQUEST_INT, MISSION_ACK."""
    mav = link.mav
    d = mav.mav
    # item 0 is home in the firmware's default (ArduSub) MAVLink face, as ArduPilot's: the origin,
    # never flown; the scenario's points follow it
    items = [(0, 0, 0.0, math.nan)] + list(items)
    mav.send(d.mission_count_encode(1, 1, len(items), 0))
    while True:
        m = mav.wait(lambda m: m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"), 3.0,
                     "MISSION_REQUEST_INT or MISSION_ACK", link.alive)
        if m.get_type() == "MISSION_ACK":
            if m.type != 0:  # MAV_MISSION_ACCEPTED
                raise HilError(f"mission upload refused (MISSION_ACK type {m.type}): "
                               f"{'; '.join(mav.statustext[-2:])}", "setup")
            return
        if not 0 <= m.seq < len(items):
            raise HilError(f"the firmware asked for mission item {m.seq} of {len(items)}", "setup")
        x, y, z, yaw = items[m.seq]
        mav.send(d.mission_item_int_encode(1, 1, m.seq, 1, 16, 0, 1, 0.0, 0.0, 0.0, yaw, x, y, z, 0))
        # MAV_FRAME_LOCAL_NED, MAV_CMD_NAV_WAYPOINT


def _dead_firmware(link: _Link, exc: RunStopped) -> RunStopped:
    """A connection that dropped because the firmware process died: say that it died."""
    try:
        link.target.proc.wait(timeout=0.2)  # the sockets close a moment before the exit is reaped
    except Exception:  # noqa: BLE001 - still running (TimeoutExpired), or no such process object
        return exc
    return HilError(f"firmware {link.target.describe_exit()} (then: {exc})", "firmware_exited", exc.step)


# The scenario key behind each firmware parameter hil_sim sets (bound controller settings name theirs).
_PARAM_KEYS = {"SPI_RADIUS": "trajectory.radius", "SPI_OMEGA": "trajectory.omega", "SPI_VZ": "trajectory.z_rate",
               "SPI_CX": "trajectory.center[0]", "SPI_CY": "trajectory.center[1]", "SPI_Z0": "trajectory.center[2]",
               "MIS_SPEED": "trajectory.speed", "MIS_ACCEL": "trajectory.accel", "MIS_JERK": "trajectory.jerk",
               "MIS_YAWRATE": "trajectory.yaw_rate", "MIS_PITCHRATE": "trajectory.pitch_rate",
               "MIS_BLEND": "trajectory.blend", "MIS_LEASH": "trajectory.leash"}


def check_parameters(scn: Scenario, params: dict[str, float]) -> None:
    """Every parameter a run would set, checked with the firmware's own table (auvmpc_params_check
    of the application library: type, finiteness, range) before any firmware starts; a refusal is a
    ScenarioError naming the scenario key, the parameter, the value and the firmware's range."""
    from .fwview import app_lib, parameter_table

    ffi, lib = app_lib()
    table = {d.name: d for d in parameter_table()}
    for name, value in params.items():
        d = table.get(name)
        if d is None:
            raise ScenarioError(f"{scn.source}: the firmware has no parameter {name}")
        r = lib.auvmpc_params_check(d.index, _f32(value), d.type)
        if r != lib.AUVMPC_PARAM_OK:
            c = lib.auvmpc_params_def(d.index)
            path = "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in d.path or ())
            key = _PARAM_KEYS.get(name) or (f"controller.dlmpc{path}" if d.path else name)
            raise ScenarioError(  # (the table's units stay with the doc tools: params.h, AUVMPC_PARAMS_DESC)
                f"{scn.source}: key '{key}' = {value:g} (firmware parameter {name}): "
                f"{ffi.string(lib.auvmpc_param_result_str(r)).decode()}: expected {c.min:g} to {c.max:g}"
                " (the firmware's range)")
    if params.get("TRAJ_SOURCE") == 1.0:  # a mission: each item within the firmware's fence (MIS_MAX_DIST)
        c = lib.auvmpc_params_def(table["MIS_MAX_DIST"].index)
        for n, (x, y, z, _) in enumerate(firmware_mission(scn)):
            dist = math.sqrt((x * 1e-4) ** 2 + (y * 1e-4) ** 2 + z * z)
            limit = getattr(c, "def")  # the default: hil_sim does not set MIS_MAX_DIST
            if dist > limit:
                raise ScenarioError(
                    f"{scn.source}: key 'trajectory.points' (mission item {n}) is {dist:.6g} m from the origin: "
                    f"expected at most {limit:g} m (the firmware's MIS_MAX_DIST, the distance "
                    "from home it accepts a mission item at)")


def _firmware_counters(link: _Link, timeout: float = 2.0) -> dict[str, int] | None:
    """The firmware's AUVMPC_LINK_STATS counters now (REQUEST_MESSAGE), None when it does not answer."""
    mav = link.mav
    try:
        if link.target.exit_status() is not None or mav.closed_peer:
            return None
        mav.send(mav.mav.command_long_encode(1, 1, 512, 0, 42201, 0, 0, 0, 0, 0, 0))  # REQUEST_MESSAGE
        m = mav.wait(lambda m: m.get_type() == "AUVMPC_LINK_STATS", timeout, "AUVMPC_LINK_STATS")
    except HilError:
        return None
    return {k: int(getattr(m, k)) for k in m.get_fieldnames()}


def _refused_odometry(link: _Link, exc: RunStopped, before: dict[str, int] | None, texts0: int) -> RunStopped:
    """A RawCommand that never came because the firmware refused the ODOMETRY (its odometry_rejected
    counter rose since the set-up): say so, with what was sent and what the firmware said; when the
    counter did not rise, the firmware took the ODOMETRY and did not answer: say that instead."""
    n0 = before.get("odometry_rejected", 0) if before is not None else 0
    now = _firmware_counters(link)
    if now is None:
        return exc
    n1 = now.get("odometry_rejected", 0)
    said = link.mav.statustext[texts0:]
    texts = f"; the firmware said (STATUSTEXT): {'; '.join(said[-3:])}" if said else "; no STATUSTEXT about it"
    if n1 > n0:
        sent = ""
        if link.last_odometry is not None:
            t_us, eta, nu = link.last_odometry
            sent = (f"; the last one sent (time_usec {t_us}): position {[f'{x:.6g}' for x in eta[:3]]} m, "
                    f"pitch/yaw {[f'{x:.6g}' for x in eta[3:5]]} rad, velocity {[f'{x:.6g}' for x in nu[:3]]} m/s, "
                    f"rates {[f'{x:.6g}' for x in nu[3:5]]} rad/s")
        return HilError(
            f"the firmware refused the ODOMETRY (AUVMPC_LINK_STATS.odometry_rejected {n0} -> {n1} during the run: "
            f"NaN, a value beyond its navigation limits or an unsupported frame, in an ODOMETRY or an "
            f"AUVMPC_WATER_CURRENT), so no RawCommand came for step "
            f"{exc.step}{sent}{texts}", "odometry_refused", exc.step)
    return HilError(f"{exc} (not a refusal: the firmware took every ODOMETRY, odometry_rejected stayed {n1}, "
                    f"and sent no RawCommand: wedged{texts})", exc.kind, exc.step)


def _with_fault_report(link: _Link | None, exc: RunStopped) -> RunStopped:
    """A fault report of the target (QEMU: the firmware's AUVMPC-FAULT line on
    its console, e.g. the watchdog on a stuck solver) is the cause of whatever
    broke next (a dropped connection, a timeout): name it."""
    report = getattr(link.target, "fault_report", None) if link is not None else None
    fault = report() if report is not None else None
    if fault:
        return HilError(f"firmware fault report: {fault} (then: {exc})", "firmware_fault", exc.step)
    return exc


def _link_stats(link: _Link, roundtrip: np.ndarray, steps: int) -> dict[str, Any]:
    mav, can = link.mav, link.can
    fw = None
    try:
        if link.target.exit_status() is None and not mav.closed_peer:
            mav.send(mav.mav.command_long_encode(1, 1, 512, 0, 42201, 0, 0, 0, 0, 0, 0))  # REQUEST_MESSAGE
            m = mav.wait(lambda m: m.get_type() == "AUVMPC_LINK_STATS", 2.0, "AUVMPC_LINK_STATS")
            fw = {k: int(getattr(m, k)) for k in m.get_fieldnames()}
    except HilError:
        fw = None
    rt = roundtrip[roundtrip > 0] * 1e3
    return {
        "firmware": " ".join(str(a) for a in link.target.proc.args) if hasattr(link.target.proc, "args") else None,
        "steps": steps,
        "odometry_sent": mav.tx_counts.get("ODOMETRY", 0),
        "water_current_sent": mav.tx_counts.get("AUVMPC_WATER_CURRENT", 0),
        "can": can.stats.as_dict(),
        "mavlink_rx": dict(sorted(mav.rx_counts.items())),
        "mavlink_tx": dict(sorted(mav.tx_counts.items())),
        "esc_status_telemetry": len(mav.esc_status),
        "esc_status_last": {int(m.index): {"rpm": list(m.rpm), "voltage": list(m.voltage), "current": list(m.current)}
                            for m in mav.esc_status},
        "roundtrip_ms": {
            "p50": float(np.percentile(rt, 50)) if rt.size else None,
            "p99": float(np.percentile(rt, 99)) if rt.size else None,
            "max": float(rt.max()) if rt.size else None,
        },
        "firmware_link_stats": fw,
        "statustext": mav.statustext[-20:],
    }
