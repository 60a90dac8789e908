"""The firmware's view of a scenario, from the firmware's own C: its parameters, mission and navigation.

* :func:`firmware_parameters`: the parameter values that make the firmware run
  the scenario as the host controller would. The controller parameters and
  the settings fields they stand for come from the firmware's parameter table
  (``firmware/app/params.c``, bound through cffi as ``auvmpc.native._auvmpc_app``:
  each parameter's name, binding and offset in ``auvmpc_settings_t``), not from
  a copy; prediction and discretisation modes by the names of the C enums.
* :func:`navigation_seen`: eta, nu and the current as the firmware decodes
  them from ODOMETRY and AUVMPC_WATER_CURRENT: the message's float32 fields,
  and the attitude from the float32 quaternion (roll included) by the
  application's own decode (``firmware/app/attitude.h``, the same module);
  :func:`roll_seen` the roll and roll rate the roll row latches from it.
* :func:`firmware_mission`, :func:`reference_trajectory`,
  :func:`reference_scenario`: the mission items and the reference as the
  firmware holds them (the target ``sil`` of hil_sim.runner runs the latter).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from auvmpc.scenarios import Scenario, ScenarioError
from auvmpc.trajectories import Path as PathRef
from auvmpc.trajectories import Spiral

#: Axis suffixes of the per-DOF parameters (MPC_O_UMAX_X ...), for reading them back by name.
OUTER_AXES = ("X", "Y", "Z", "TH", "PS")
INNER_AXES = ("U", "V", "W", "Q", "R")

_APP: list[Any] = []


def app_lib() -> tuple[Any, Any]:
    """``(ffi, lib)`` of the firmware application's binding (float: the parameter table, the attitude decode)."""
    if not _APP:
        try:
            mod = importlib.import_module("auvmpc.native._auvmpc_app")
        except ImportError as exc:  # pragma: no cover - depends on the build
            raise ImportError(f"the firmware application's binding is missing; run `make native` ({exc})") from exc
        _APP.extend((mod.ffi, mod.lib))
    return _APP[0], _APP[1]


@dataclass(frozen=True)
class ParamDef:
    """One parameter of the firmware's table: name, MAV_PARAM_TYPE, binding (auvmpc_param_bind_t) and, for
    a controller parameter, the path of its field in the settings dict (keys and indices)."""

    index: int
    name: str
    type: int
    bind: int
    path: tuple[str | int, ...] | None


_TABLE: list[ParamDef] = []


def field_paths(ffi: Any, ctype: Any, base: int = 0, prefix: tuple[str | int, ...] = ()) -> dict[int, tuple]:
    """Offset -> path (keys and indices into the settings dict) of every scalar field of a struct type."""
    paths: dict[int, tuple] = {}
    for name, fld in ctype.fields:
        off = base + fld.offset
        path = (*prefix, name)
        if fld.type.kind == "struct":
            paths.update(field_paths(ffi, fld.type, off, path))
        elif fld.type.kind == "array":
            step = ffi.sizeof(fld.type.item)
            for i in range(fld.type.length):
                paths[off + i * step] = (*path, i)
        else:
            paths[off] = path
    return paths


def parameter_table() -> list[ParamDef]:
    """The firmware's parameter table, in its order (auvmpc_params_def), with the field of each bound one."""
    if not _TABLE:
        ffi, lib = app_lib()
        paths = field_paths(ffi, ffi.typeof("auvmpc_settings_t"))
        for i in range(lib.auvmpc_params_count()):
            d = lib.auvmpc_params_def(i)
            bound = d.bind != lib.AUVMPC_PARAM_BIND_APP
            _TABLE.append(ParamDef(index=i, name=ffi.string(d.name).decode(), type=int(d.type), bind=int(d.bind),
                                   path=paths[int(d.offset)] if bound else None))
    return list(_TABLE)


def _enum_values(ffi: Any, ctype: str, prefix: str) -> dict[str, int]:
    """Name -> value of a C enum of the cdef (AUVMPC_PRED_LTV -> "ltv")."""
    return {k[len(prefix):].lower(): int(v) for k, v in ffi.typeof(ctype).relements.items()}


def _get(d: Any, path: tuple) -> Any:
    for key in path:
        d = d[key]
    return d


def _bound_value(ffi: Any, lib: Any, bind: int, value: Any) -> float:
    """A settings value as the parameter carries it (params.c's auvmpc_params_read_bound)."""
    if bind == lib.AUVMPC_PARAM_BIND_PRED and isinstance(value, str):
        return float(_enum_values(ffi, "auvmpc_pred_mode_t", "AUVMPC_PRED_")[value])
    if bind == lib.AUVMPC_PARAM_BIND_DISC and isinstance(value, str):
        return float(_enum_values(ffi, "auvmpc_disc_t", "AUVMPC_DISC_")[value])
    if bind == lib.AUVMPC_PARAM_BIND_BOOL:
        return 1.0 if value else 0.0
    return float(value)


def controller_parameters(scn: Scenario, settings: dict[str, Any], defaults: dict[str, Any]) -> dict[str, float]:
    """The bound parameters of the table, from the settings; a setting that differs from the default
    (what the firmware starts with) and has no parameter is a ScenarioError naming it."""
    ffi, lib = app_lib()
    p: dict[str, float] = {}
    bound = set()
    for d in parameter_table():
        if d.path is not None:
            p[d.name] = _bound_value(ffi, lib, d.bind, _get(settings, d.path))
            bound.add(d.path)
    for path in sorted(set(field_paths(ffi, ffi.typeof("auvmpc_settings_t")).values()) - bound, key=str):
        v, dv = _get(settings, path), _get(defaults, path)
        if v != dv:
            key = ".".join(str(k) for k in path)
            raise ScenarioError(f"{scn.source}: [controller.dlmpc] {key} = {v!r} has no firmware parameter "
                                f"(the firmware runs {dv!r}); it cannot be run through HIL")
    return p


def firmware_parameters(scn: Scenario, settings: dict[str, Any], defaults: dict[str, Any], told: bool) -> dict:
    """Parameter name -> value that make the firmware run the scenario as the host would.

    settings: the effective C settings of the host controller; defaults: those
    of a default controller (what the firmware starts with). A setting that
    differs from the default and has no parameter is an error naming it.
    """
    p = controller_parameters(scn, settings, defaults)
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
        # one planned path through the whole mission: the host's reference (auvmpc.trajectories)
        # plans it so; the firmware's parts (MIS_PARTS 1, its default) have no host model yet
        p["MIS_PARTS"] = 0
        for name, key in _MIS_PARAMS.items():
            p[name] = getattr(traj, key)
    p["MPC_USE_CUR"] = 1.0 if told else 0.0
    # Lockstep runs as fast as the host goes; a stall of the host (GC, a busy
    # machine) must not trip the firmware's navigation failsafe: it judges the
    # navigation's silence on the control clock the host drives (FS_NAV_CLK).
    p["FS_NAV_TMO"] = 10.0
    p["FS_NAV_CLK"] = 1.0
    p["EST_HELD"] = 1.0  # the host holds its navigation source's solution between updates
    p.update(estimator_parameters(scn))
    return {k: float(v) for k, v in p.items()}


def estimator_parameters(scn: Scenario) -> dict[str, float]:
    """The estimator's parameters for a scenario, as auvmpc.sil runs the designed MPC: on with a
    [navigation] table (its figures, auvmpc.navigation.estimator_config), off without one."""
    from auvmpc.navigation import estimator_config

    if scn.navigation is None:
        return {"EST_ENABLE": 0.0}
    cfg, lat_us = estimator_config(scn.navigation, scn.dt)
    s = cfg["nav_sigma"]
    return {"EST_ENABLE": 1.0, "EST_NAV_LAT": lat_us * 1e-6, "EST_SIG_XY": s[0], "EST_SIG_Z": s[2],
            "EST_SIG_TH": s[3], "EST_SIG_PS": s[4], "EST_SIG_UVW": s[5], "EST_SIG_QR": s[8]}


def estimator_of_parameters(params: dict[str, float]) -> tuple[dict[str, Any], int] | None:
    """The estimator configuration (auvmpc_est_config_t fields) and latency (us) the firmware builds
    from these parameters (app_nav.c: float32 values, x = y, u = v = w, q = r); None when it is off."""
    if not params.get("EST_ENABLE", 1.0):
        return None
    f = lambda name, default: float(np.float32(params.get(name, default)))  # noqa: E731
    xy, z, th, ps = f("EST_SIG_XY", 0.05), f("EST_SIG_Z", 0.02), f("EST_SIG_TH", 0.0035), f("EST_SIG_PS", 0.0087)
    uvw, qr = f("EST_SIG_UVW", 0.01), f("EST_SIG_QR", 0.002)
    cfg = {"nav_sigma": [xy, xy, z, th, ps, uvw, uvw, uvw, qr, qr], "q_current": f("EST_Q_CUR", 0.003),
           "gate": f("EST_GATE", 6.0)}
    lat_us = int(np.float32(f("EST_NAV_LAT", 0.1)) * np.float32(1e6) + np.float32(0.5))
    return cfg, lat_us


def mission_max() -> int:
    """Most waypoints of the firmware's mission (AUVMPC_TRAJ_WAYPOINTS_MAX = AUVMPC_REF_POINTS_MAX - 1: the
    length of auvmpc_ref_path_t's node array, less the start)."""
    from auvmpc.native import load

    ffi, _ = load("float")
    return int(dict(ffi.typeof("auvmpc_ref_path_t").fields)["node"].type.length) - 1


#: The mission path's parameters and the limits they carry (auvmpc_ref_limits_t).
_MIS_PARAMS = {"MIS_SPEED": "speed", "MIS_ACCEL": "accel", "MIS_JERK": "jerk", "MIS_YAWRATE": "yaw_rate",
               "MIS_PITCHRATE": "pitch_rate", "MIS_BLEND": "blend", "MIS_LEASH": "leash"}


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
    if len(traj.points) > mission_max():
        raise ScenarioError(f"{scn.source}: key 'trajectory.points': {len(traj.points)} points, expected at most "
                            f"{mission_max()} for the firmware's mission")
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
                      center=(_f32(traj.center[0]), _f32(traj.center[1]), _f32(traj.center[2])), scheme="rotated", precision=precision)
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
    # ts always: a float controller's settings hold it as float32 already (0.1 s), and a table
    # without it would run the default
    table = {"outer": _round_f32(settings["outer"]), "inner": _round_f32(settings["inner"]),
             "ts": _f32(settings["ts"])}
    cs = dict(scn.controller_settings)
    cs["dlmpc"] = table
    return dataclasses.replace(scn, trajectory=reference_trajectory(scn, precision), controller_settings=cs)


def navigation_seen(eta: Any, nu: Any, current: Any, roll: Any = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """eta, nu and the current as the firmware decodes them (its ODOMETRY and AUVMPC_WATER_CURRENT intake).

    ODOMETRY's fields are float32 (the message's wire format); the attitude
    goes through the float32 quaternion, which the application's decode
    (attitude.h, bound in auvmpc.native._auvmpc_app) normalises and turns back
    into pitch and yaw. roll: (roll, roll rate) of a 6-DOF plant, which hil_sim's
    ODOMETRY puts into the quaternion too (None: 0, the 5-DOF plant's), so that
    pitch and yaw are decoded from the same float32 quaternion as the firmware's.
    """
    ffi, lib = app_lib()
    phi = 0.0 if roll is None else float(roll[0])
    q = ffi.new("float[4]", quaternion(float(eta[3]), float(eta[4]), phi))
    att = ffi.new("float[3]")
    lib.auvmpc_app_attitude(q, att)
    eta_fw = np.array([_f32(eta[0]), _f32(eta[1]), _f32(eta[2]), float(att[0]), float(att[1])])
    nu_fw = np.array([_f32(v) for v in nu])
    cur_fw = None if current is None else np.array([_f32(v) for v in current])
    return eta_fw, nu_fw, cur_fw


def roll_seen(eta: Any, roll: Any) -> tuple[float, float]:
    """The (roll, roll rate) the firmware latches for its allocation's roll row (app_sched.c): the roll
    decoded from ODOMETRY's float32 quaternion (with pitch and yaw, attitude.h) and the float32 roll rate."""
    ffi, lib = app_lib()
    q = ffi.new("float[4]", quaternion(float(eta[3]), float(eta[4]), float(roll[0])))
    att = ffi.new("float[3]")
    lib.auvmpc_app_attitude(q, att)
    return float(att[2]), _f32(roll[1])


def quaternion(theta: float, psi: float, phi: float = 0.0) -> list[float]:
    """[w x y z] of roll phi (0: the 5-DOF plant's), pitch theta, yaw psi (ZYX): what hil_sim sends
    in ODOMETRY."""
    ct, st = math.cos(theta / 2), math.sin(theta / 2)
    cp, sp = math.cos(psi / 2), math.sin(psi / 2)
    if phi == 0.0:
        return [ct * cp, -st * sp, st * cp, ct * sp]
    cf, sf = math.cos(phi / 2), math.sin(phi / 2)
    return [cf * ct * cp + sf * st * sp, sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp]


#: ODOMETRY's pose and velocity covariances: unknown (the first entry NaN, as MAVLink specifies).
NAN21 = [math.nan] + [0.0] * 20


def odometry_msg(d: Any, t_us: int, eta: Any, nu: Any, roll: Any = None) -> Any:
    """The ODOMETRY hil_sim sends (HIL, PIL and SITL alike) of the 5-DOF pose eta and velocity nu at
    t_us; roll: (roll, roll rate) of a 6-DOF plant (None: 0, the 5-DOF plant's), in the quaternion
    and rollspeed. d: a pymavlink MAVLink object (its odometry_encode)."""
    phi, p = (0.0, 0.0) if roll is None else (float(roll[0]), float(roll[1]))
    q = quaternion(float(eta[3]), float(eta[4]), phi)
    return d.odometry_encode(t_us, 1, 12,  # MAV_FRAME_LOCAL_NED, MAV_FRAME_BODY_FRD
                             float(eta[0]), float(eta[1]), float(eta[2]), q,
                             float(nu[0]), float(nu[1]), float(nu[2]), p, float(nu[3]), float(nu[4]),
                             NAN21, NAN21, 0, 0, 100)
