"""One HIL run: the host plant against a firmware target in lockstep.

Per plant step i (t = i dt), the lockstep of docs/design.md:

1. when the scenario tells the controller the current: AUVMPC_WATER_CURRENT
   with the current of this step (what a DVL's water track would give);
2. ODOMETRY with time_usec = t (NED pose, body velocity, rates);
3. wait for the RawCommand that answers it (a timeout names the step);
4. the commands drive the rotors (first-order lag), the curve and the
   geometry give tau (auvmpc.thrusters), the plant integrates one dt;
5. the ESCs report (esc.Status, NodeStatus) on the simulation clock.

Target ``sil`` is the reference HIL is compared with: ``auvmpc.sil.run``
with the thruster option (the same allocation, curve, quantization and rotor
lag), its controller in the firmware's precision and given what the firmware
is given: the parameters as float32 (settings and spiral), and eta, nu and the
current as the firmware decodes them from ODOMETRY and AUVMPC_WATER_CURRENT
(:func:`navigation_seen`).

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

import ctypes
import ctypes.util
import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from auvmpc import metrics as mt
from auvmpc import sil as host_sil
from auvmpc.navigation import describe as _nav_describe
from auvmpc.plant import NDOF, Plant
from auvmpc.scenarios import Scenario, ScenarioError
from auvmpc.thrusters import NTHR, Thrusters
from auvmpc.trajectories import Path as PathRef
from auvmpc.trajectories import Spiral

from .errors import HilError

TARGETS = ("posix", "qemu", "sil")
_MODE = {"paper": 0, "ltv": 1, "rti": 2}
_DISC = {"euler": 0, "tustin": 1}
_OUTER_AX = ("X", "Y", "Z", "TH", "PS")
_INNER_AX = ("U", "V", "W", "Q", "R")
_VEC_FIELDS = {"q": "Q", "q_terminal": "QT", "r": "R", "u_min": "UMIN", "u_max": "UMAX", "du_max": "DU",
               "y_min": "YMIN", "y_max": "YMAX"}
_SCALAR_FIELDS = {"np": "NP", "nc": "NC", "n_soft_steps": "NSOFT", "soft_l1": "SL1", "soft_l2": "SL2"}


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


# ----------------------------------------------------------------- parameters


def firmware_parameters(scn: Scenario, settings: dict[str, Any], defaults: dict[str, Any], told: bool) -> dict:
    """Parameter name -> value that make the firmware run the scenario as the host would.

    settings: the effective C settings of the host controller; defaults: those
    of a default controller (what the firmware starts with). A setting that
    differs from the default and has no parameter is an error naming it.
    """
    p: dict[str, float] = {}
    p["MPC_TS"] = settings["ts"]
    p["MPC_RESTORING"] = 1.0 if settings["use_restoring"] else 0.0
    p["MPC_WARM"] = 1.0 if settings["warm_start"] else 0.0
    p["MPC_QP_MAXIT"] = settings["qp"]["max_iter"]
    p["MPC_HOLD_MAX"] = settings["hold_max"]
    p["MPC_O_FF"] = 1.0 if settings["outer_feedforward"] else 0.0
    p["MPC_I_DISC"] = _DISC[settings["inner_disc"]] if isinstance(settings["inner_disc"], str) \
        else int(settings["inner_disc"])
    p["MPC_CUR_RHO"] = settings["current_persistence"]
    p["MPC_CUR_WIN"] = settings["current_mean_window"]
    p["MPC_CEST_K"] = settings["current_estimate_gain"]
    p["MPC_CEST_MAX"] = settings["current_estimate_max"]
    for loop, pfx, axes in (("outer", "MPC_O_", _OUTER_AX), ("inner", "MPC_I_", _INNER_AX)):
        s = settings[loop]
        p[pfx + "PRED"] = _MODE[s["mode"]] if isinstance(s["mode"], str) else int(s["mode"])
        for f, name in _SCALAR_FIELDS.items():
            p[pfx + name] = s[f]
        for f, name in _VEC_FIELDS.items():
            for i, ax in enumerate(axes):
                p[f"{pfx}{name}_{ax}"] = s[f][i]
    unmapped = {
        "qp.primal_tol": (settings["qp"].get("primal_tol"), defaults["qp"].get("primal_tol")),
        "qp.dual_tol": (settings["qp"].get("dual_tol"), defaults["qp"].get("dual_tol")),
        "qp.pivot_tol": (settings["qp"].get("pivot_tol"), defaults["qp"].get("pivot_tol")),
    }
    for key, (v, d) in unmapped.items():
        if v != d:
            raise ScenarioError(f"{scn.source}: [controller.dlmpc] {key} = {v!r} has no firmware parameter "
                                f"(the firmware runs {d!r}); it cannot be run through HIL")
    if scn.controller_vehicle:
        raise ScenarioError(f"{scn.source}: [controller.vehicle] model overrides have no firmware parameter; "
                            "the firmware's controller uses the default vehicle")
    traj = scn.trajectory
    if isinstance(traj, Spiral):
        p["TRAJ_SOURCE"] = 0
        p["SPI_RADIUS"] = traj.radius
        p["SPI_OMEGA"] = traj.omega
        p["SPI_VZ"] = traj.z_rate
        p["SPI_CX"], p["SPI_CY"], p["SPI_Z0"] = traj.center
    else:
        firmware_mission(scn)  # refuses what a mission cannot carry
        p["TRAJ_SOURCE"] = 1
        for name, key in _MIS_PARAMS.items():
            p[name] = getattr(traj, key)
    p["MPC_USE_CUR"] = 1.0 if told else 0.0
    # Lockstep runs as fast as the host goes; a stall of the host (GC, a busy
    # machine) must not trip the firmware's navigation failsafe.
    p["FS_NAV_TMO"] = 10.0
    return {k: float(v) for k, v in p.items()}


#: The mission path's parameters and the limits they carry (auvmpc_ref_limits_t).
_MIS_PARAMS = {"MIS_SPEED": "speed", "MIS_ACCEL": "accel", "MIS_JERK": "jerk", "MIS_YAWRATE": "yaw_rate",
               "MIS_PITCHRATE": "pitch_rate", "MIS_BLEND": "blend", "MIS_LEASH": "leash"}
_MISSION_MAX = 64


def firmware_mission(scn: Scenario) -> list[tuple[int, int, float, float]]:
    """The mission items (x, y as MISSION_ITEM_INT's 1e-4 m, z, yaw param4) that make the firmware fly
    the scenario's waypoints or station; a reference a mission cannot carry is a ScenarioError."""
    traj = scn.trajectory
    if not isinstance(traj, PathRef):
        raise ScenarioError(f"{scn.source}: trajectory type '{traj.name}' cannot be loaded into the firmware")
    if traj.start_time > 0:
        raise ScenarioError(f"{scn.source}: key 'trajectory.start_time' = {traj.start_time!r}: expected 0 for a "
                            "HIL/PIL run (the firmware starts the mission at once)")
    if traj.final_theta != 0.0:
        raise ScenarioError(f"{scn.source}: key 'trajectory.theta' = {traj.final_theta!r}: expected 0 for a "
                            "HIL/PIL run (a mission ends level)")
    if len(traj.points) > _MISSION_MAX:
        raise ScenarioError(f"{scn.source}: key 'trajectory.points': {len(traj.points)} points, expected at most "
                            f"{_MISSION_MAX} for the firmware's mission")
    items = []
    for k, (x, y, z) in enumerate(traj.points):
        if not (abs(x) <= 1e5 and abs(y) <= 1e5 and abs(z) <= 1e4):
            raise ScenarioError(f"{scn.source}: key 'trajectory.points' = {[x, y, z]!r}: expected north and east "
                                "within 100 km and depth within 10 km (a mission item)")
        last = k == len(traj.points) - 1
        yaw = traj.final_psi if last and traj.final_psi is not None else math.nan
        items.append((round(x * 1e4), round(y * 1e4), _f32(z), _f32(yaw)))
    return items


def _f32(x: float) -> float:
    return float(np.float32(x))


def _round_f32(x):
    if isinstance(x, dict):
        return {k: _round_f32(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return type(x)(_round_f32(v) for v in x)
    if isinstance(x, float):
        return _f32(x)
    return x


def reference_trajectory(scn: Scenario, precision: str):
    """The scenario's reference as the firmware holds and computes it: the spiral's parameters as float32
    and its horizon the firmware's way; a path from the mission items as the firmware decodes them
    (float32 x = x_int * 1e-4, z, yaw) and the MIS_* parameters (float32), in the firmware's precision."""
    traj = scn.trajectory
    if isinstance(traj, Spiral):
        return Spiral(radius=_f32(traj.radius), omega=_f32(traj.omega), z_rate=_f32(traj.z_rate),
                      center=tuple(_f32(c) for c in traj.center), scheme="rotated", precision=precision)
    f = np.float32
    items = firmware_mission(scn)
    points = [[float(f(xi) * f(1e-4)), float(f(yi) * f(1e-4)), z] for xi, yi, z, _ in items]
    yaw = items[-1][3]
    lim = {key: _f32(getattr(traj, key)) for key in _MIS_PARAMS.values()}
    return PathRef(points=points, final_theta=0.0, final_psi=None if math.isnan(yaw) else yaw,
                   precision=precision, name=traj.name, **lim)


def reference_scenario(scn: Scenario, settings: dict[str, Any], precision: str) -> Scenario:
    """The scenario as the firmware holds it: the loops' settings as float32 parameters and the reference
    of reference_trajectory."""
    table = {"outer": _round_f32(settings["outer"]), "inner": _round_f32(settings["inner"])}
    if _f32(settings["ts"]) != settings["ts"]:
        table["ts"] = _f32(settings["ts"])
    cs = dict(scn.controller_settings)
    cs["dlmpc"] = table
    return dataclasses.replace(scn, trajectory=reference_trajectory(scn, precision), controller_settings=cs)


_libm = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")


def _libm_fn(name: str, nargs: int, single: bool):
    fn = getattr(_libm, name)
    kind = ctypes.c_float if single else ctypes.c_double
    fn.restype, fn.argtypes = kind, [kind] * nargs
    return fn


_asinf = _libm_fn("asinf", 1, True)
_atan2f = _libm_fn("atan2f", 2, True)


def navigation_seen(eta, nu, current):
    """eta, nu and the current as the firmware decodes them (app_on_odometry, app_on_water_current).

    ODOMETRY's fields are float32; the attitude goes through the float32
    quaternion, is normalised and turned back into pitch and yaw in float
    arithmetic with libm's asinf/atan2f, operation by operation as the
    firmware does (C99 float arithmetic without contraction is IEEE single:
    numpy float32 scalars give the same bits).
    """
    f = np.float32
    q0, q1, q2, q3 = (f(v) for v in _quaternion(float(eta[3]), float(eta[4])))
    qn = q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3
    sc = f(1.0) / np.sqrt(qn)
    qw, qx, qy, qz = q0 * sc, q1 * sc, q2 * sc, q3 * sc
    sp = f(2.0) * (qw * qy - qz * qx)
    sp = min(max(sp, f(-1.0)), f(1.0))
    theta = _asinf(float(sp))
    psi = _atan2f(float(f(2.0) * (qw * qz + qx * qy)), float(f(1.0) - f(2.0) * (qy * qy + qz * qz)))
    eta_fw = np.array([_f32(eta[0]), _f32(eta[1]), _f32(eta[2]), theta, psi])
    nu_fw = np.array([_f32(v) for v in nu])
    cur_fw = None if current is None else np.array([_f32(v) for v in current])
    return eta_fw, nu_fw, cur_fw


# --------------------------------------------------------------------- helpers


def _quaternion(theta: float, psi: float) -> list[float]:
    """[w x y z] of roll 0, pitch theta, yaw psi (ZYX)."""
    ct, st = math.cos(theta / 2), math.sin(theta / 2)
    cp, sp = math.cos(psi / 2), math.sin(psi / 2)
    return [ct * cp, -st * sp, st * cp, ct * sp]


class _Link:
    """A firmware target with its two connections, set up for a scenario."""

    def __init__(self, cfg: HilConfig):
        from . import firmware
        from .canbus import CanEndpoint
        from .mav import MavEndpoint

        self.cfg = cfg
        if cfg.target == "posix":
            self.target = firmware.start_posix(Path(cfg.firmware) if cfg.firmware else None,
                                               precision=cfg.precision)
        else:
            self.target = firmware.start_qemu(Path(cfg.firmware) if cfg.firmware else None)
        try:
            self.mav = MavEndpoint(self.target.mavlink_port, tlog=cfg.tlog, gcs=cfg.gcs)
            self.can = CanEndpoint(self.target.can_port)
        except BaseException:
            self.target.stop()
            raise
        self.nan21 = [math.nan] + [0.0] * 20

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
        m = mav.wait(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name, 3.0,
                     f"PARAM_VALUE of {name}", self.alive)
        if _f32(m.param_value) != _f32(value):
            texts = "; ".join(mav.statustext[-2:])
            raise HilError(f"firmware refused {name} = {value!r} (kept {m.param_value!r}): {texts}", "setup")

    def odometry(self, t_us: int, eta: np.ndarray, nu: np.ndarray) -> None:
        mav = self.mav
        q = _quaternion(float(eta[3]), float(eta[4]))
        d = mav.mav
        msg = d.odometry_encode(t_us, 1, 12,  # MAV_FRAME_LOCAL_NED, MAV_FRAME_BODY_FRD
                                float(eta[0]), float(eta[1]), float(eta[2]), q,
                                float(nu[0]), float(nu[1]), float(nu[2]), 0.0, float(nu[3]), float(nu[4]),
                                self.nan21, self.nan21, 0, 0, 100)
        self.can.discard_pending()  # the RawCommand waited for next answers this ODOMETRY
        mav.send(msg)

    def water_current(self, t_us: int, v: np.ndarray) -> None:
        d = self.mav.mav
        self.mav.send(d.auvmpc_water_current_encode(t_us, float(v[0]), float(v[1]), float(v[2]), math.nan, 100))


# ------------------------------------------------------------------------ run


def run(scn: Scenario, cfg: HilConfig | None = None, progress: Callable[[int, int], None] | None = None) -> HilResult:
    """Run a scenario through a target; a HilError is caught into the result (partial log kept).

    progress: optional ``(done, total)`` called after each control step of the loop (a progress bar;
    as auvmpc.sil.run's), not during the set-up."""
    cfg = cfg or HilConfig()
    if cfg.target not in TARGETS:
        raise ValueError(f"target: expected one of {', '.join(TARGETS)}, got {cfg.target!r}")
    duration = scn.duration if cfg.duration is None else float(cfg.duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"duration: expected a positive number of seconds, got {duration!r}")
    told = bool(scn.disturbance.told)

    # The host controller of the same scenario: the reference for `sil`, and
    # the source of the settings the firmware gets.
    if cfg.precision not in ("float", "double"):
        raise ValueError(f"precision: expected float or double, got {cfg.precision!r}")
    ctl, _ = host_sil.build_controller(scn, "dlmpc", cfg.precision)
    settings = ctl.ctl.settings
    from auvmpc.native import Controller

    defaults = Controller.default_settings(cfg.precision)
    params = firmware_parameters(scn, settings, defaults, told)
    ts = float(settings["ts"])
    ratio = ts / scn.dt
    sub = round(ratio)
    if sub < 1 or abs(ratio - sub) > 1e-9:
        raise ScenarioError(f"{scn.source}: ts = {ts} s is not a whole multiple of plant.dt = {scn.dt} s")
    every = int(cfg.odometry_every)
    if every < 1 or sub % every != 0:
        raise ScenarioError(f"odometry_every: expected a divisor of ts / plant.dt = {sub}, got {cfg.odometry_every!r}")
    if cfg.target == "sil":
        return _run_reference(scn, cfg, duration, settings, params, progress)
    n_samples = math.floor(duration / ts + 1e-9)
    n_steps = n_samples * sub
    current = scn.disturbance.realize(n_steps + 1, scn.dt, scn.seed)
    plant = Plant(params=scn.plant, dt=scn.dt, state=np.concatenate([scn.eta0, scn.nu0]))
    thr = Thrusters(cfg.precision, cfg.thruster_time_constant)
    # The reference the firmware flies, computed by the host as well (the same C module, fed what the
    # firmware is fed): the logged eta_d, and the check of POSITION_TARGET_LOCAL_NED.
    traj = reference_trajectory(scn, cfg.precision)
    traj.start(navigation_seen(scn.eta0, scn.nu0, None)[0])
    n_ref = int(settings["outer"]["np"])
    # logged: a spiral's own samples (double), as before; a path's flown reference
    log_traj = scn.trajectory if isinstance(scn.trajectory, Spiral) else traj
    nav = scn.navigation.realize(n_steps, scn.seed) if scn.navigation is not None else None

    log = {
        "t": np.zeros(n_steps + 1),
        "eta": np.zeros((n_steps + 1, NDOF)),
        "nu": np.zeros((n_steps + 1, NDOF)),
        "eta_d": np.zeros((n_steps + 1, NDOF)),
        "tau": np.zeros((n_steps + 1, NDOF)),
        "cmd": np.zeros((n_steps + 1, NTHR), dtype=np.int16),
        "current": current.values[: n_steps + 1].copy(),
        "t_samples": np.arange(n_samples) * ts,
        "tau_samples": np.zeros((n_samples, NDOF)),
        "cmd_samples": np.zeros((n_samples, NTHR), dtype=np.int16),
        "ts": np.array(ts),
    }
    roundtrip = np.zeros(n_steps)
    link = None
    esc = None
    error: HilError | None = None
    i = 0
    wall0 = time.perf_counter()
    setup_s = 0.0
    loop0 = None
    try:
        from .esc import EscBank

        link = _Link(cfg)
        esc = EscBank(link.can, thr, cfg.esc_status_hz)
        _setup(link, params, scn)
        setup_s = time.perf_counter() - wall0
        loop0 = time.perf_counter()
        cmd = np.zeros(NTHR, dtype=np.int16)
        for i in range(n_steps):
            t = i * scn.dt
            t_us = round(t * 1e6)
            eta, nu = plant.eta.copy(), plant.nu.copy()
            eta_tx, nu_tx = eta, nu
            if nav is not None:
                nav.record(i, eta, nu)
                eta_tx, nu_tx = nav.seen(i)
            if i % sub == 0:
                traj.update(t, navigation_seen(eta_tx, nu_tx, None)[0], ts, n_ref)
            if i % every != 0:
                esc.poll(t)
            else:
                if told and i % sub == 0:
                    # what the controller uses at its step; fresh on the firmware's wall clock
                    link.water_current(t_us, current.at_step(i))
                r0 = time.perf_counter()
                link.odometry(t_us, eta_tx, nu_tx)
                # The ESCs report while the firmware computes (the MPC step on
                # control steps): their state is that of the end of the last step.
                esc.poll(t)
                cmd = np.array(link.can.wait_raw_command(cfg.step_timeout, i, link.watch), dtype=np.int16)
                roundtrip[i] = time.perf_counter() - r0
                link.mav.pump(0.0)
                if link.mav.invalid is not None:  # disarmed, mode switched or navigation lost
                    raise HilError(f"run invalid: {link.mav.invalid}", "invalid_run", i)
            if i % sub == 0:
                k = i // sub
                log["cmd_samples"][k] = cmd
                log["tau_samples"][k] = thr.tau_of(thr.thrust_of(cmd))
                if progress is not None:
                    progress(k + 1, n_samples)
            tau = thr.step(cmd, scn.dt)
            log["t"][i], log["eta"][i], log["nu"][i] = t, eta, nu
            log["eta_d"][i], log["tau"][i], log["cmd"][i] = log_traj.eta(t), tau, cmd
            plant.step(tau, current.at_step(i))
            if not np.isfinite(plant.state).all():
                raise HilError(f"plant state not finite after step {i}", "bad_input", i)
        i = n_steps
        log["t"][i], log["eta"][i], log["nu"][i] = i * scn.dt, plant.eta, plant.nu
        log["eta_d"][i], log["tau"][i], log["cmd"][i] = log_traj.eta(i * scn.dt), log["tau"][i - 1], cmd
        loop_s = time.perf_counter() - loop0
    except HilError as exc:
        if exc.step is None and loop0 is not None:
            exc = HilError(f"{exc} (at step {i}, t = {i * scn.dt:g} s)", exc.kind, i)
        if link is not None and exc.kind in ("connection", "timeout"):
            exc = _dead_firmware(link, exc)
        error = _with_fault_report(link, exc)
        loop_s = time.perf_counter() - wall0 - setup_s
    finally:
        link_stats = _link_stats(link, roundtrip[: max(i, 1)], i) if link is not None else {}
        if link is not None:
            link.close()
    done = i if error is not None else n_steps
    if error is not None:
        # Keep what was simulated: the logs up to the step that failed.
        # rows 0..done-1 are complete; row done has the state the failed step started from
        log["t"][done], log["eta"][done], log["nu"][done] = done * scn.dt, plant.eta, plant.nu
        log["eta_d"][done] = log_traj.eta(done * scn.dt)
        if done > 0:
            log["tau"][done], log["cmd"][done] = log["tau"][done - 1], log["cmd"][done - 1]
        for key in ("t", "eta", "nu", "eta_d", "tau", "cmd", "current"):
            log[key] = log[key][: done + 1]
        ks = (done + sub - 1) // sub
        for key in ("t_samples", "tau_samples", "cmd_samples"):
            log[key] = log[key][:ks]
    metrics = None
    if len(log["t"]) > 1 and log["t"][-1] >= scn.metric_start and len(log["tau_samples"]) > 0:
        limits = {"tau_max": np.asarray(settings["inner"]["u_max"], dtype=float), "tol": 1e-3}
        metrics = mt.compute(log, scn.metric_start, limits, {})
    sim_s = done * scn.dt
    timing = {"wall_s": time.perf_counter() - wall0, "setup_s": setup_s, "loop_s": loop_s,
              "simulated_s": sim_s, "real_time_factor": sim_s / loop_s if loop_s > 0 else math.inf}
    config = {
        "target": cfg.target,
        "precision": cfg.precision,
        "firmware": link_stats.get("firmware"),
        "seed": scn.seed,
        "duration": n_samples * ts,
        "ts": ts,
        "plant_dt": scn.dt,
        "current_told": told,
        "mode": settings["outer"]["mode"],
        "metric_start": scn.metric_start,
        "odometry_every": every,
        "navigation": None if scn.navigation is None else _nav_describe(scn.navigation, scn.dt),
        "thrusters": {"time_constant": cfg.thruster_time_constant, "esc_status_hz": cfg.esc_status_hz,
                      "quantization_step_N": thr.quantization_step()},
        "parameters": params,
    }
    return HilResult(scenario=scn.name, config=config, log=log, metrics=metrics, link=link_stats,
                     timing=timing, error=str(error) if error else None,
                     error_kind=error.kind if error else None, steps_done=done)


def _run_reference(scn: Scenario, cfg: HilConfig, duration: float, settings: dict[str, Any],
                   params: dict[str, float], progress: Callable[[int, int], None] | None = None) -> HilResult:
    """Target sil: auvmpc.sil with the thruster option, fed what the firmware is fed."""
    ref = reference_scenario(scn, settings, cfg.precision)
    wall0 = time.perf_counter()
    r = host_sil.run(ref, "dlmpc", precision=cfg.precision, duration=duration,
                     thrusters=cfg.thruster_time_constant, measure=navigation_seen, progress=progress)
    wall = time.perf_counter() - wall0
    log = r.log
    log["tau_controller_samples"] = log["tau_samples"]
    log["tau_samples"] = log["tau_cmd_samples"]
    if isinstance(scn.trajectory, Spiral):
        # errors against the scenario's spiral, as the HIL run measures them
        log["eta_d"] = np.array([scn.trajectory.eta(t) for t in log["t"]])
    limits = {"tau_max": np.asarray(settings["inner"]["u_max"], dtype=float), "tol": 1e-3}
    metrics = mt.compute(log, scn.metric_start, limits, {})
    n = len(log["t"]) - 1
    thr_cfg = r.config["thrusters"]
    config = {
        "target": "sil", "precision": cfg.precision, "seed": scn.seed, "duration": r.config["duration"],
        "ts": r.config["ts"], "plant_dt": scn.dt, "current_told": r.config["current_told"],
        "mode": r.config["mode"], "metric_start": scn.metric_start,
        "thrusters": {"time_constant": thr_cfg["time_constant"], "esc_status_hz": None,
                      "quantization_step_N": thr_cfg["quantization_step_N"]},
        "parameters": params,
    }
    sim_s = n * scn.dt
    timing = {"wall_s": wall, "setup_s": 0.0, "loop_s": wall, "simulated_s": sim_s,
              "real_time_factor": sim_s / wall if wall > 0 else math.inf}
    return HilResult(scenario=scn.name, config=config, log=log, metrics=metrics, link={}, timing=timing,
                     steps_done=n)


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


def _dead_firmware(link: _Link, exc: HilError) -> HilError:
    """A connection that dropped because the firmware process died: say that it died."""
    try:
        link.target.proc.wait(timeout=0.2)  # the sockets close a moment before the exit is reaped
    except Exception:  # noqa: BLE001 - still running (TimeoutExpired), or no such process object
        return exc
    return HilError(f"firmware {link.target.describe_exit()} (then: {exc})", "firmware_exited", exc.step)


def _with_fault_report(link: _Link | None, exc: HilError) -> HilError:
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
