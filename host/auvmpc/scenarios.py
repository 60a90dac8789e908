"""Scenario files (TOML): trajectory, duration, initial state, disturbance,
plant overrides (model mismatch) and controller settings. docs/scenarios.md is
the schema; three scenarios are built in (``scenarios/*.toml``).

A bad file raises :class:`ScenarioError` naming the file, the key, the value
and what was expected.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import vehicles
from .disturbances import DisturbanceSpec, GaussMarkov
from .inputcheck import MAX_NESTING, InputError, check_limits, check_vehicle
from .navigation import NavigationSpec
from .plant import NDOF, VehicleParams
from .thrusters import Fault
from .trajectories import PATH_DEFAULTS, PITCH_MAX, POINTS_MAX, Spiral, Trajectory
from .trajectories import Path as PathRef

BUILTIN_DIR = Path(__file__).with_name("scenarios")


class ScenarioError(ValueError):
    """A scenario file or name is wrong. ``str()`` is a complete message for the user."""


def builtin_names() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


# ----------------------------------------------------------------- validation
# A schema entry is a type tag: "number", "posnumber", "nonneg", "int", "bool", "str",
# ("vec", n), "points", "table" (free-form, checked later by its consumer) or a dict.

_VEHICLE = {
    "m": "posnumber",
    "iy": "posnumber",
    "iz": "posnumber",
    "x_udot": "number",
    "y_vdot": "number",
    "z_wdot": "number",
    "m_qdot": "number",
    "n_rdot": "number",
    "d_lin": ("vec", NDOF),
    "d_quad": ("vec", NDOF),
    "w_gml": "nonneg",
    "zg": "number",
}

_SCHEMA: dict[str, Any] = {
    # vehicle presets and thruster faults (docs/vehicles.md, docs/thrusters.md)
    "vehicle": "str",
    "fault": "faults",
    "name": "str",
    "description": "str",
    "duration": "posnumber",
    "metric_start": "nonneg",
    "seed": "int",
    "plant": {"dt": "posnumber", "vehicle": _VEHICLE, "dof": "int"},
    "initial": {"eta": ("vec", NDOF), "nu": ("vec", NDOF)},
    "trajectory": {
        "type": "str",
        "radius": "posnumber",
        "omega": "number",
        "z_rate": "number",
        "center": ("vec", 3),
        "points": "points",
        "speed": "posnumber",
        "blend": "nonneg",
        "start_time": "nonneg",
        "accel": "posnumber",
        "jerk": "posnumber",
        "yaw_rate": "posnumber",
        "pitch_rate": "posnumber",
        "leash": "nonneg",
        "position": ("vec", 3),
        "theta": "number",
        "psi": "number",
    },
    "navigation": {
        "position_sigma": ("vec", 2),
        "depth_sigma": "nonneg",
        "attitude_sigma": ("vec", 2),
        "velocity_sigma": ("vec", 3),
        "rate_sigma": ("vec", 2),
        "rate_hz": "posnumber",
        "latency": "nonneg",
    },
    "disturbance": {
        "current_ned": ("vec", 3),
        "random_sigma": "nonneg",
        "random_hold": "posnumber",
        "told": "bool",
        "gauss_markov": {"mean": ("vec", 3), "time_constant": "posnumber", "sigma": "nonneg"},
    },
    "controller": {"vehicle": _VEHICLE, "dlmpc": "table", "mpc": "table", "tsmc": "table"},
}

_PATH_LIMITS = {"accel", "jerk", "yaw_rate", "pitch_rate", "blend", "leash"}
_TRAJ_KEYS = {
    "spiral": {"radius", "omega", "z_rate", "center"},
    "waypoints": {"points", "speed", "start_time"} | _PATH_LIMITS,
    "station": {"position", "theta", "psi", "speed", "start_time"} | _PATH_LIMITS,
}
#: Cruise speed of the way to a station, m/s.
STATION_SPEED = 0.5


def _fail(src: str, key: str, value: Any, expected: str) -> ScenarioError:
    return ScenarioError(f"{src}: key '{key}' = {value!r}: expected {expected}")


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_value(src: str, key: str, value: Any, kind: Any) -> None:
    if isinstance(kind, dict):
        if not isinstance(value, dict):
            raise _fail(src, key, value, "a table")
        for k, v in value.items():
            sub = f"{key}.{k}" if key else k
            if k not in kind:
                raise _fail(
                    src, sub, v, f"no such key (allowed in [{key or 'top level'}]: {', '.join(sorted(kind))})"
                )
            _check_value(src, sub, v, kind[k])
        return
    if kind == "faults":  # [[fault]] tables: thruster (1-based), at (s), kind, value
        if not isinstance(value, list) or not all(isinstance(f, dict) for f in value):
            raise _fail(src, key, value, "[[fault]] tables")
        for n, f in enumerate(value):
            extra = set(f) - {"thruster", "at", "kind", "value"}
            if extra:
                k = min(extra)
                raise _fail(src, f"fault[{n}].{k}", f[k], "no such key (allowed: at, kind, thruster, value)")
            for req in ("thruster", "at", "kind"):
                if req not in f:
                    raise ScenarioError(f"{src}: key 'fault[{n}].{req}' is missing")
            if f["kind"] in ("stuck", "weak") and "value" not in f:
                raise ScenarioError(f"{src}: key 'fault[{n}].value' is missing (needed by kind '{f['kind']}')")
            try:
                Fault(**f)
            except (TypeError, ValueError) as exc:
                field_name = str(exc).split(" ", 1)[0]
                raise _fail(src, f"fault[{n}].{field_name}", f.get(field_name),
                            str(exc).split(": ", 1)[-1].removeprefix("expected ")) from None
        return
    if kind == "table":
        if not isinstance(value, dict):
            raise _fail(src, key, value, "a table")
        _check_finite_tree(src, key, value)
        return
    if kind == "str":
        if not isinstance(value, str):
            raise _fail(src, key, value, "a string")
        return
    if kind == "bool":
        if not isinstance(value, bool):
            raise _fail(src, key, value, "true or false")
        return
    if kind == "int":
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise _fail(src, key, value, "a non-negative integer")
        return
    if kind in ("number", "posnumber", "nonneg"):
        if not _is_num(value) or not math.isfinite(value):
            raise _fail(src, key, value, "a finite number")
        if kind == "posnumber" and value <= 0:
            raise _fail(src, key, value, "a number > 0")
        if kind == "nonneg" and value < 0:
            raise _fail(src, key, value, "a number >= 0")
        return
    if isinstance(kind, tuple) and kind[0] == "vec":
        n = kind[1]
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(_is_num(x) and math.isfinite(x) for x in value)
        ):
            raise _fail(src, key, value, f"a list of {n} finite numbers")
        return
    if kind == "points":
        if (
            not isinstance(value, list)
            or len(value) < 2
            or not all(
                isinstance(p, list) and len(p) == 3 and all(_is_num(x) and math.isfinite(x) for x in p)
                for p in value
            )
        ):
            raise _fail(
                src, key, value, "a list of at least two [north, east, down] points of finite numbers"
            )
        return
    raise AssertionError(kind)  # pragma: no cover


#: A scenario name: it names the figure files of --plot, so a file name's characters, no path.
NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._+-]{0,63}$")


def _check_name(src: str, name: str) -> None:
    if not NAME_RE.match(name):
        raise _fail(src, "name", name if len(name) <= 80 else name[:77] + "...",
                    "1 to 64 letters, digits, '.', '_', '+' or '-', starting with a letter or digit "
                    "(it names the figure files)")


def _check_nesting(src: str, key: str, value: Any, depth: int) -> None:
    """Arrays and tables nested at most MAX_NESTING deep (a deeper file is a mistake, and would
    overflow the recursion of the checks below)."""
    if depth > MAX_NESTING:
        raise _fail(src, key or "(top level)", "<nested deeper>", f"at most {MAX_NESTING} nested arrays or tables")
    if isinstance(value, dict):
        for k, v in value.items():
            _check_nesting(src, f"{key}.{k}" if key else str(k), v, depth + 1)
    elif isinstance(value, list):
        for v in value:
            _check_nesting(src, key, v, depth + 1)


def _check_finite_tree(src: str, key: str, value: Any) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _check_finite_tree(src, f"{key}.{k}", v)
    elif isinstance(value, list):
        for v in value:
            if _is_num(v) and not math.isfinite(v):
                raise _fail(src, key, value, "finite numbers")
            if isinstance(v, (dict, list)):
                _check_finite_tree(src, key, v)
    elif _is_num(value) and not math.isfinite(value):
        raise _fail(src, key, value, "a finite number")


# ------------------------------------------------------------------ scenario


@dataclass
class Scenario:
    """A parsed, validated scenario."""

    name: str
    source: str
    description: str
    duration: float
    metric_start: float
    seed: int
    dt: float
    plant: VehicleParams
    eta0: np.ndarray
    nu0: np.ndarray
    trajectory: Trajectory
    trajectory_table: dict[str, Any]
    disturbance: DisturbanceSpec
    navigation: NavigationSpec | None = None
    controller_vehicle: dict[str, Any] = field(default_factory=dict)
    controller_settings: dict[str, dict[str, Any]] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)
    vehicle: str = vehicles.DEFAULT  # the preset (auvmpc.vehicles)
    faults: list[Fault] = field(default_factory=list)
    plant_dof: int | None = None  # [plant] dof: 5 or 6; None: the preset's (plant.make_plant)

    def controller_model(self) -> dict[str, Any]:
        """The controllers' vehicle: the preset's model with [controller.vehicle]'s overrides (the
        paper preset: the overrides alone, on the C library's default)."""
        if self.vehicle == vehicles.DEFAULT:
            return dict(self.controller_vehicle)
        return {**vehicles.preset(self.vehicle).model, **self.controller_vehicle}


def load(name_or_path: str) -> Scenario:
    """Load a built-in scenario by name or a TOML file by path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"{name_or_path}: no such scenario file")
        src = str(p)
    else:
        p = BUILTIN_DIR / f"{name_or_path}.toml"
        if not p.is_file():
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}: expected one of {', '.join(builtin_names())} "
                "or a path to a .toml file"
            )
        src = f"{name_or_path} ({p})"
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{src}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{src}: arrays or tables nested too deep: expected at most {MAX_NESTING} levels") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{src}: cannot read: {exc}") from None
    return from_dict(data, src, default_name=p.stem)


def from_dict(data: Mapping[str, Any], src: str = "<scenario>", default_name: str = "scenario") -> Scenario:
    """Validate a scenario given as a dict (what the TOML file parses to)."""
    data = dict(data)
    _check_nesting(src, "", data, 0)
    _check_value(src, "", data, _SCHEMA)
    if "name" in data:
        _check_name(src, data["name"])
    try:
        check_limits(src, data)  # the ranges (auvmpc.inputcheck.SCENARIO_LIMITS), before anything uses them
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    for required in ("duration", "trajectory"):
        if required not in data:
            raise ScenarioError(f"{src}: key '{required}' is missing")
    plant_t = data.get("plant", {})
    dt = float(plant_t.get("dt", 0.05))
    if dt > 0.05:
        raise _fail(src, "plant.dt", dt, "at most 0.05 s (the RK4 step)")
    dof = plant_t.get("dof")
    if dof is not None and dof not in (5, 6):
        raise _fail(src, "plant.dof", dof, "5 or 6 (the default: 6 for a preset that simulates roll)")
    vehicle = data.get("vehicle", vehicles.DEFAULT)
    try:
        vehicles.preset(vehicle)
    except ValueError as exc:
        raise _fail(src, "vehicle", vehicle, str(exc).split(": ", 1)[-1].removeprefix("expected ")) from None
    try:
        plant = VehicleParams.from_preset(vehicle, plant_t.get("vehicle"))
    except ValueError as exc:
        raise ScenarioError(f"{src}: [plant.vehicle]: {exc}") from None
    try:
        check_vehicle(src, "plant.vehicle", plant, dt)
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    ini = data.get("initial", {})
    eta0 = np.asarray(ini.get("eta", [0.0] * NDOF), dtype=float)
    nu0 = np.asarray(ini.get("nu", [0.0] * NDOF), dtype=float)
    if abs(eta0[3]) >= math.pi / 2 - 1e-3:
        raise _fail(src, "initial.eta", ini.get("eta"), "a pitch angle inside (-pi/2, pi/2)")
    traj_t = dict(data["trajectory"])
    trajectory = _trajectory(src, traj_t)
    dist_t = data.get("disturbance", {})
    gm_t = dist_t.get("gauss_markov")
    gm = None
    if gm_t is not None:
        gm = GaussMarkov(
            mean=tuple(gm_t.get("mean", [0.0, 0.0, 0.0])),
            time_constant=float(gm_t.get("time_constant", 60.0)),
            sigma=float(gm_t.get("sigma", 0.0)),
        )
    dist = DisturbanceSpec(
        current_ned=tuple(float(x) for x in dist_t.get("current_ned", [0.0, 0.0, 0.0])),
        random_sigma=float(dist_t.get("random_sigma", 0.0)),
        random_hold=float(dist_t.get("random_hold", 0.5)),
        gauss_markov=gm,
        told=bool(dist_t.get("told", True)),
    )
    duration = float(data["duration"])
    nav = None
    if "navigation" in data:
        try:
            nav = NavigationSpec.from_table(data["navigation"], dt)
        except ValueError as exc:
            key, value, expected = exc.args
            raise _fail(src, f"navigation.{key}", value, expected) from None
    metric_start = float(data.get("metric_start", 20.0))
    if metric_start >= duration:
        raise _fail(src, "metric_start", metric_start, f"less than duration ({duration})")
    ctl = data.get("controller", {})
    return Scenario(
        name=str(data.get("name", default_name)),
        source=src,
        description=str(data.get("description", "")),
        duration=duration,
        metric_start=metric_start,
        seed=int(data.get("seed", 1)),
        dt=dt,
        plant=plant,
        eta0=eta0,
        nu0=nu0,
        trajectory=trajectory,
        trajectory_table=traj_t,
        disturbance=dist,
        navigation=nav,
        controller_vehicle=dict(ctl.get("vehicle", {})),
        controller_settings={k: dict(ctl.get(k, {})) for k in ("dlmpc", "mpc", "tsmc")},
        raw=dict(data),
        vehicle=vehicle,
        faults=[Fault(**f) for f in data.get("fault", [])],
        plant_dof=dof,
    )


def _trajectory(src: str, t: dict[str, Any]) -> Trajectory:
    kind = t.get("type")
    if kind not in _TRAJ_KEYS:
        raise _fail(src, "trajectory.type", kind, f"one of {', '.join(sorted(_TRAJ_KEYS))}")
    extra = set(t) - _TRAJ_KEYS[kind] - {"type"}
    if extra:
        k = min(extra)
        raise _fail(
            src,
            f"trajectory.{k}",
            t[k],
            f"no such key for type '{kind}' (allowed: {', '.join(sorted(_TRAJ_KEYS[kind]))})",
        )
    if kind == "spiral":
        return Spiral(
            radius=float(t.get("radius", 10.0)),
            omega=float(t.get("omega", 0.03)),
            z_rate=float(t.get("z_rate", -0.05)),
            center=tuple(t.get("center", [0.0, 0.0, 0.0])),
        )
    lim = {k: float(t.get(k, PATH_DEFAULTS[k])) for k in _PATH_LIMITS}
    start_time = float(t.get("start_time", 0.0))
    if kind == "station":
        theta = float(t.get("theta", 0.0))
        if abs(theta) > PITCH_MAX:
            raise _fail(src, "trajectory.theta", t["theta"], f"a pitch within +-{PITCH_MAX} rad")
        return PathRef(points=[list(t.get("position", [0.0, 0.0, 0.0]))], speed=float(t.get("speed", STATION_SPEED)),
                    final_theta=theta, final_psi=float(t.get("psi", 0.0)), start_time=start_time,
                    name="station", **lim)
    for req in ("points", "speed"):
        if req not in t:
            raise ScenarioError(f"{src}: key 'trajectory.{req}' is missing (needed by type 'waypoints')")
    if len(t["points"]) > POINTS_MAX:
        raise _fail(src, "trajectory.points", f"<{len(t['points'])} points>", f"at most {POINTS_MAX} points")
    try:
        return PathRef(points=t["points"], speed=float(t["speed"]), start_time=start_time, name="waypoints", **lim)
    except ValueError as exc:
        raise _fail(src, "trajectory.points", t["points"], str(exc)) from None
