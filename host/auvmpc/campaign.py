"""Campaigns: many seeded runs from one spec file (docs/campaigns.md is the schema).

A spec names base scenarios, controllers, fixed overrides (``[set]``), grids
(``[grid]``, a cartesian product) and sampled parameters (``[sample]``), all
addressed by the dotted key path of the scenario file (``initial.eta[4]``,
``controller.dlmpc.outer.np``), so any key a scenario accepts can be varied
without code here. :func:`load_spec` validates the file; :func:`expand` turns
it into the list of runs, each a self-contained :class:`RunInput` whose
``key`` is the SHA-256 of its full input; :func:`run_one` executes one run
(SIL in process, or HIL through the POSIX firmware) and returns its row.

Randomness: the value of a sampled parameter (and a run's scenario seed) is
drawn from a generator seeded by a hash of (campaign seed, base scenario,
sample index, key path), never from the order in which runs are made or
finish. So the same spec gives the same runs whatever the number of workers
or the engine, and every controller and grid point of a scenario meets the
same samples (common random numbers).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import scenarios
from .controllers import CONTROLLERS
from .inputcheck import OPTION_LIMITS, InputError, check_scenario
from .plant import NDOF, VehicleParams
from .scenarios import ScenarioError


def _target_backends() -> dict[str, str]:
    """Campaign backend name -> the hil_sim target it runs through (the target registry,
    hil_sim/targets.py: every target with a ``campaign`` name)."""
    from hil_sim.targets import campaign_backends

    return campaign_backends()


#: The backends besides in-process "sil": each runs through a firmware target.
TARGET_BACKENDS = _target_backends()
BACKENDS = ("sil", *TARGET_BACKENDS)
DISTRIBUTIONS = ("uniform", "normal", "choice", "polar")
OPS = ("set", "scale", "add")

#: Failure thresholds and their defaults (docs/campaigns.md, "Failed runs").
FAILURE_DEFAULTS: dict[str, float | None] = {
    "runaway": 5.0,  # m: max position error after metric_start above this
    "held_qp": 0.0,  # held QP solves (outer + inner) above this
    "mean_error": None,  # m: mean position error after metric_start above this (off by default)
    "max_error": None,  # m: max position error after metric_start above this (off by default)
}

_PATH_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


#: Most runs of one campaign (the plan is built in memory before the first run).
MAX_RUNS = 1_000_000


class SpecError(ValueError):
    """A campaign spec is wrong; ``str()`` is one complete line for the user."""


def _fail(src: str, key: str, value: Any, expected: str) -> SpecError:
    return SpecError(f"{src}: key '{key}' = {value!r}: expected {expected}")


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


# --------------------------------------------------------------- key paths


def parse_path(src: str, key: str, path: Any) -> list[tuple[str, int | None]]:
    """``"a.b[2].c"`` -> [("a", None), ("b", 2), ("c", None)]; a bad path is a SpecError."""
    if not isinstance(path, str) or not path:
        raise _fail(src, key, path, "a dotted key path such as 'initial.eta[4]'")
    parts = []
    for p in path.split("."):
        m = _PATH_PART.match(p)
        if not m:
            raise _fail(src, key, path, "a dotted key path of names with an optional [index], "
                                        "such as 'initial.eta[4]' or 'controller.dlmpc.outer.np'")
        parts.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return parts


def _vec_default(names: list[str]) -> list[float] | None:
    """The documented default of a list-valued scenario key that a file may leave out."""
    dotted = ".".join(names)
    zeros = {"initial.eta": NDOF, "initial.nu": NDOF, "disturbance.current_ned": 3,
             "disturbance.gauss_markov.mean": 3, "trajectory.center": 3, "trajectory.position": 3}
    if dotted in zeros:
        return [0.0] * zeros[dotted]
    return None


def _scalar_default(names: list[str]) -> Any:
    """Table 1 for the vehicle keys (plant and controller model) when a file leaves them out."""
    if len(names) == 3 and names[1] == "vehicle" and names[0] in ("plant", "controller"):
        v = getattr(VehicleParams(), names[2], None)
        return list(v) if isinstance(v, tuple) else v
    return _vec_default(names)


def get_path(data: Mapping[str, Any], parts: list[tuple[str, int | None]]) -> Any:
    """The value at a path (documented defaults where the file leaves a key out), or None."""
    cur: Any = data
    names: list[str] = []
    for n, (name, idx) in enumerate(parts):
        names.append(name)
        nxt = cur.get(name) if isinstance(cur, Mapping) else None
        if nxt is None:
            nxt = _scalar_default(names)
        if nxt is None and idx is None and n < len(parts) - 1:
            nxt = {}  # a table the file leaves out
        if idx is not None:
            if not isinstance(nxt, list) or idx >= len(nxt):
                return None
            nxt = nxt[idx]
        cur = nxt
        if cur is None:
            return None
    return cur


def set_path(data: dict[str, Any], parts: list[tuple[str, int | None]], value: Any, src: str, key: str) -> None:
    """Set a value at a path, making missing tables; an index needs the list (or its documented default)."""
    cur = data
    names: list[str] = []
    for n, (name, idx) in enumerate(parts):
        names.append(name)
        last = n == len(parts) - 1
        if idx is None:
            if last:
                cur[name] = value
                return
            nxt = cur.get(name)
            if nxt is None:
                nxt = cur[name] = {}
            if not isinstance(nxt, dict):
                raise _fail(src, key, ".".join(names), "a path through tables (this key is not a table)")
            cur = nxt
            continue
        lst = cur.get(name)
        if lst is None:
            lst = _scalar_default(names)
            if lst is None:
                raise _fail(src, key, ".".join(names), "a list the base scenario has (set it under [set] "
                                                       "first, then vary one element)")
            lst = list(lst)
        if not isinstance(lst, list) or idx >= len(lst):
            raise _fail(src, key, f"{'.'.join(names)}[{idx}]",
                        f"an index into a list of the base scenario (it has {lst!r})")
        lst = list(lst)
        cur[name] = lst
        if last:
            lst[idx] = value
            return
        if not isinstance(lst[idx], dict):
            lst[idx] = {}
        cur = lst[idx]


# -------------------------------------------------------------------- spec


@dataclass
class Param:
    """A sampled parameter: where it goes, its distribution, how it combines with the base value."""

    path: str
    parts: list[tuple[str, int | None]]
    dist: str
    args: dict[str, Any]
    op: str = "set"

    def columns(self) -> list[str]:
        if self.dist == "polar":
            return [f"sample.{self.path}.speed", f"sample.{self.path}.direction"]
        return [f"sample.{self.path}"]


@dataclass
class ControllerSpec:
    """One controller of the campaign: name, label, MPC prediction mode, whether it is told the current."""

    name: str
    label: str
    mode: str | None = None
    told: bool | None = None


@dataclass
class Spec:
    """A validated campaign spec."""

    name: str
    source: str
    seed: int
    scenarios: list[tuple[str, str, dict[str, Any]]]  # (label, how it was named, raw table)
    controllers: list[ControllerSpec]
    set_values: list[tuple[str, list[tuple[str, int | None]], Any]]
    grid: list[tuple[str, list[tuple[str, int | None]], list[Any]]]
    params: list[Param]
    count: int
    duration: float | None
    precision: str | None
    thrusters: float | None
    backend: str
    failure: dict[str, float | None]
    raw: dict[str, Any] = field(default_factory=dict)


_TOP_KEYS = {"campaign", "controller", "set", "grid", "sample", "failure"}
_CAMPAIGN_KEYS = {"name", "description", "seed", "scenarios", "duration", "precision", "thrusters", "backend"}
_CONTROLLER_KEYS = {"name", "label", "mode", "told"}


def load_spec(path: str | Path) -> Spec:
    """Read and validate a campaign spec (TOML); every mistake is one SpecError line."""
    p = Path(path)
    src = str(p)
    if not p.is_file():
        raise SpecError(f"{src}: no such campaign spec file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{src}: not valid TOML: {exc}") from None
    except RecursionError:
        from .inputcheck import MAX_NESTING

        raise SpecError(f"{src}: arrays or tables nested too deep: expected at most {MAX_NESTING} levels") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{src}: cannot read: {exc}") from None
    return spec_from_dict(data, src, base_dir=p.parent, default_name=p.stem)


def spec_from_dict(data: Mapping[str, Any], src: str = "<spec>", base_dir: Path | None = None,
                   default_name: str = "campaign") -> Spec:
    """Validate a spec given as the dict its TOML parses to."""
    base_dir = Path(".") if base_dir is None else base_dir
    for k, v in data.items():
        if k not in _TOP_KEYS:
            raise _fail(src, k, v, f"no such key (allowed at the top level: {', '.join(sorted(_TOP_KEYS))})")
    camp = data.get("campaign")
    if not isinstance(camp, dict):
        raise SpecError(f"{src}: key 'campaign' is missing: expected a [campaign] table with 'scenarios'")
    for k, v in camp.items():
        if k not in _CAMPAIGN_KEYS:
            raise _fail(src, f"campaign.{k}", v, f"no such key (allowed in [campaign]: "
                                                 f"{', '.join(sorted(_CAMPAIGN_KEYS))})")
    name = camp.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise _fail(src, "campaign.name", name, "a non-empty string")
    seed = camp.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _fail(src, "campaign.seed", seed, "a non-negative integer")
    scn_list = camp.get("scenarios")
    if not isinstance(scn_list, list) or not scn_list or not all(isinstance(s, str) and s for s in scn_list):
        raise _fail(src, "campaign.scenarios", scn_list,
                    f"a non-empty list of built-in scenario names ({', '.join(scenarios.builtin_names())}) "
                    "or .toml paths (relative to the spec)")
    scns: list[Any] = []
    for s in scn_list:
        where = s
        if s.endswith(".toml") or "/" in s:
            where = str((base_dir / s) if not Path(s).is_absolute() else Path(s))
        try:
            scn = scenarios.load(where)
        except ScenarioError as exc:
            raise SpecError(f"{src}: key 'campaign.scenarios' = {s!r}: {exc}") from None
        label = scn.name
        if any(label == x[0] for x in scns):
            raise _fail(src, "campaign.scenarios", scn_list, f"distinct scenarios (two are named {label!r})")
        scns.append((label, where, copy.deepcopy(scn.raw)))
    duration = camp.get("duration")
    if duration is not None and not (_is_num(duration) and duration > 0):
        raise _fail(src, "campaign.duration", duration, "a number of seconds > 0")
    precision = camp.get("precision")
    if precision is not None and precision not in ("double", "float"):
        raise _fail(src, "campaign.precision", precision, "'double' or 'float'")
    thrusters = camp.get("thrusters")
    if thrusters is not None and not (_is_num(thrusters) and thrusters >= 0):
        raise _fail(src, "campaign.thrusters", thrusters, "the rotors' time constant in s (a number >= 0)")
    backend = camp.get("backend", "sil")
    if backend not in BACKENDS:
        raise _fail(src, "campaign.backend", backend, f"one of {', '.join(BACKENDS)}")

    ctl_raw = data.get("controller")
    if ctl_raw is None:
        raise SpecError(f"{src}: key 'controller' is missing: expected [[controller]] tables with a 'name' "
                        f"({', '.join(CONTROLLERS)})")
    if not isinstance(ctl_raw, list) or not ctl_raw:
        raise _fail(src, "controller", ctl_raw, "[[controller]] tables (an array of tables)")
    controllers: list[Any] = []
    for i, c in enumerate(ctl_raw):
        key = f"controller[{i}]"
        if not isinstance(c, dict):
            raise _fail(src, key, c, "a table")
        for k, v in c.items():
            if k not in _CONTROLLER_KEYS:
                raise _fail(src, f"{key}.{k}", v, f"no such key (allowed: {', '.join(sorted(_CONTROLLER_KEYS))})")
        cname = c.get("name")
        if cname not in CONTROLLERS:
            raise _fail(src, f"{key}.name", cname, f"one of {', '.join(CONTROLLERS)}")
        mode = c.get("mode")
        if mode is not None and (mode not in ("paper", "ltv") or cname == "tsmc"):
            raise _fail(src, f"{key}.mode", mode, "'paper' or 'ltv' (dlmpc and mpc only)")
        told = c.get("told")
        if told is not None and (not isinstance(told, bool) or cname != "dlmpc"):
            raise _fail(src, f"{key}.told", told, "true or false (dlmpc only: the baselines are never told)")
        clabel: Any = c.get("label")
        if clabel is None:
            clabel = cname + (f" {mode}" if mode else "") + (" not told" if told is False else "")
        if not isinstance(clabel, str) or not clabel:
            raise _fail(src, f"{key}.label", clabel, "a non-empty string")
        if any(clabel == x.label for x in controllers):
            raise _fail(src, f"{key}.label", clabel, "a label no other controller of the spec has")
        controllers.append(ControllerSpec(cname, clabel, mode, told))

    set_t = data.get("set", {})
    if not isinstance(set_t, dict):
        raise _fail(src, "set", set_t, "a table of key path = value")
    set_values = []
    for path, v in set_t.items():
        set_values.append((path, parse_path(src, f"set.{path}", path), v))

    grid_t = data.get("grid", {})
    if not isinstance(grid_t, dict):
        raise _fail(src, "grid", grid_t, "a table of key path = [values]")
    grid = []
    for path, vals in grid_t.items():
        parts = parse_path(src, f"grid.{path}", path)
        if not isinstance(vals, list) or not vals:
            raise _fail(src, f"grid.{path}", vals, "a non-empty list of values")
        grid.append((path, parts, vals))

    samp = data.get("sample", {})
    if not isinstance(samp, dict):
        raise _fail(src, "sample", samp, "a table with 'count' and [sample.params]")
    for k, v in samp.items():
        if k not in ("count", "params"):
            raise _fail(src, f"sample.{k}", v, "no such key (allowed in [sample]: count, params)")
    count = samp.get("count", 1)
    if not isinstance(count, int) or isinstance(count, bool) or count < 1:
        raise _fail(src, "sample.count", count, "an integer >= 1 (samples per scenario, grid point and controller)")
    params_t = samp.get("params", {})
    if not isinstance(params_t, dict):
        raise _fail(src, "sample.params", params_t, "a table of key path = {dist = ...}")
    params = [_param(src, path, d) for path, d in params_t.items()]
    varied = [x[0] for x in grid] + [x.path for x in params]
    dup = {p for p in varied if varied.count(p) > 1}
    if dup:
        raise _fail(src, "grid/sample.params", min(dup), "each key path varied in one place only")

    fail_t = data.get("failure", {})
    if not isinstance(fail_t, dict):
        raise _fail(src, "failure", fail_t, "a table of thresholds")
    failure = dict(FAILURE_DEFAULTS)
    for k, v in fail_t.items():
        if k not in FAILURE_DEFAULTS:
            raise _fail(src, f"failure.{k}", v, f"no such key (allowed in [failure]: "
                                                f"{', '.join(sorted(FAILURE_DEFAULTS))})")
        if not (_is_num(v) and v >= 0):
            raise _fail(src, f"failure.{k}", v, "a number >= 0")
        failure[k] = float(v)

    spec = Spec(name=name, source=src, seed=seed, scenarios=scns, controllers=controllers,
                set_values=set_values, grid=grid, params=params, count=count, duration=duration,
                precision=precision, thrusters=thrusters, backend=backend, failure=failure, raw=dict(data))
    return spec


def _range_or_dist(src: str, key: str, v: Any) -> dict[str, Any]:
    if isinstance(v, list) and len(v) == 2 and all(_is_num(x) for x in v) and v[0] <= v[1]:
        return {"dist": "uniform", "low": float(v[0]), "high": float(v[1])}
    if isinstance(v, dict):
        return _dist_args(src, key, v, allow_polar=False)
    raise _fail(src, key, v, "[low, high] (uniform) or a {dist = ...} table")


def _dist_args(src: str, key: str, d: Any, allow_polar: bool = True) -> dict[str, Any]:
    if not isinstance(d, dict):
        raise _fail(src, key, d, "a table {dist = 'uniform'|'normal'|'choice'|'polar', ...}")
    dist = d.get("dist")
    allowed = DISTRIBUTIONS if allow_polar else DISTRIBUTIONS[:3]
    if dist not in allowed:
        raise _fail(src, f"{key}.dist", dist, f"one of {', '.join(allowed)}")
    keys = {"uniform": {"low", "high"}, "normal": {"mean", "sd", "low", "high"}, "choice": {"values"},
            "polar": {"speed", "direction", "down"}}[str(dist)] | {"dist", "op"}
    for k, v in d.items():
        if k not in keys:
            raise _fail(src, f"{key}.{k}", v, f"no such key for dist '{dist}' (allowed: {', '.join(sorted(keys))})")
    out: dict[str, Any] = {"dist": dist}
    if dist == "uniform":
        for k in ("low", "high"):
            if not _is_num(d.get(k)):
                raise _fail(src, f"{key}.{k}", d.get(k), "a finite number")
        if d["low"] > d["high"]:
            raise _fail(src, f"{key}.high", d["high"], f"a number >= low ({d['low']})")
        out.update(low=float(d["low"]), high=float(d["high"]))
    elif dist == "normal":
        if not _is_num(d.get("mean")):
            raise _fail(src, f"{key}.mean", d.get("mean"), "a finite number")
        if not (_is_num(d.get("sd")) and d["sd"] >= 0):
            raise _fail(src, f"{key}.sd", d.get("sd"), "a standard deviation (a number >= 0)")
        out.update(mean=float(d["mean"]), sd=float(d["sd"]))
        for k in ("low", "high"):  # optional truncation by clipping
            if k in d:
                if not _is_num(d[k]):
                    raise _fail(src, f"{key}.{k}", d[k], "a finite number (the clip bound)")
                out[k] = float(d[k])
        if "low" in out and "high" in out and out["low"] > out["high"]:
            raise _fail(src, f"{key}.high", out["high"], f"a number >= low ({out['low']})")
    elif dist == "choice":
        vals = d.get("values")
        if not isinstance(vals, list) or not vals:
            raise _fail(src, f"{key}.values", vals, "a non-empty list of values")
        out["values"] = vals
    else:
        out["speed"] = _range_or_dist(src, f"{key}.speed", d.get("speed"))
        out["direction"] = _range_or_dist(src, f"{key}.direction", d.get("direction"))
        down = d.get("down", 0.0)
        if not _is_num(down):
            raise _fail(src, f"{key}.down", down, "a finite number (the current's down component, m/s)")
        out["down"] = float(down)
    return out


def _param(src: str, path: str, d: Any) -> Param:
    key = f"sample.params.{path}"
    parts = parse_path(src, key, path)
    args = _dist_args(src, key, d)
    op = d.get("op", "set")
    if op not in OPS:
        raise _fail(src, f"{key}.op", op, f"one of {', '.join(OPS)} (the base value is replaced, multiplied or added to)")
    if op != "set" and args["dist"] in ("choice", "polar"):
        raise _fail(src, f"{key}.op", op, f"'set' (dist '{args['dist']}' sets the value)")
    if path == "seed" and args["dist"] != "choice":
        raise _fail(src, f"{key}.dist", args["dist"], "'choice' (a seed is an integer)")
    return Param(path=path, parts=parts, dist=args["dist"], args=args, op=op)


# --------------------------------------------------------------- expansion


def _rng(*key: Any) -> np.random.Generator:
    h = hashlib.sha256(json.dumps(key, sort_keys=True, separators=(",", ":")).encode()).digest()
    return np.random.default_rng(int.from_bytes(h[:16], "little"))


def _draw(args: dict[str, Any], rng: np.random.Generator) -> Any:
    dist = args["dist"]
    if dist == "uniform":
        return float(rng.uniform(args["low"], args["high"]))
    if dist == "normal":
        v = float(rng.normal(args["mean"], args["sd"]))
        if "low" in args:
            v = max(v, args["low"])
        if "high" in args:
            v = min(v, args["high"])
        return v
    if dist == "choice":
        return copy.deepcopy(args["values"][int(rng.integers(len(args["values"])))])
    raise AssertionError(dist)  # pragma: no cover


def draw_param(p: Param, campaign_seed: int, scenario: str, sample: int) -> tuple[Any, dict[str, Any]]:
    """The value of a sampled parameter for one sample, and its columns (by name)."""
    rng = _rng("auvmpc-campaign", campaign_seed, scenario, sample, p.path)
    if p.dist == "polar":
        speed = _draw(p.args["speed"], rng)
        direction = _draw(p.args["direction"], rng)
        v = [speed * math.cos(direction), speed * math.sin(direction), p.args["down"]]
        return v, {f"sample.{p.path}.speed": speed, f"sample.{p.path}.direction": direction}
    v = _draw(p.args, rng)
    return v, {f"sample.{p.path}": v}


def derived_seed(campaign_seed: int, scenario: str, sample: int) -> int:
    """A run's scenario seed (its disturbance draws): from the campaign seed, the scenario and the sample."""
    return int(_rng("auvmpc-campaign-seed", campaign_seed, scenario, sample).integers(0, 2**31 - 1))


@dataclass
class RunInput:
    """Everything one run depends on; ``key`` hashes all of it except ``index`` and ``columns``."""

    index: int
    key: str
    backend: str
    scenario_label: str
    scenario: dict[str, Any]
    controller: str
    label: str
    mode: str | None
    precision: str
    thrusters: float | None
    sample: int
    columns: dict[str, Any]
    firmware: str | None = None  # hil: the POSIX firmware binary (not part of the key)

    def identity(self) -> dict[str, Any]:
        return {"backend": self.backend, "scenario": self.scenario, "controller": self.controller,
                "mode": self.mode, "precision": self.precision, "thrusters": self.thrusters}


def canonical(obj: Any) -> str:
    """JSON with sorted keys and repr floats: the text a run key hashes."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_key(identity: dict[str, Any]) -> str:
    return hashlib.sha256(canonical(identity).encode()).hexdigest()


def expand(spec: Spec, backend: str | None = None) -> list[RunInput]:
    """Every run of the spec, in a fixed order (scenario, grid point, controller, sample).

    Each run's scenario table is validated here (a bad value is a SpecError naming
    the spec, the key, the value and what was expected).
    """
    backend = backend or spec.backend
    if backend not in BACKENDS:
        raise SpecError(f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    precision = spec.precision or ("float" if backend in TARGET_BACKENDS else "double")
    if backend in TARGET_BACKENDS:
        for c in spec.controllers:
            if c.name != "dlmpc" or c.mode == "paper":
                raise SpecError(f"{spec.source}: key 'controller' = {c.label!r}: expected dlmpc in its configured "
                                "(ltv) mode for --backend hil (the firmware runs the designed MPC)")
    thrusters = spec.thrusters
    if backend in TARGET_BACKENDS and thrusters is None:
        thrusters = 0.1  # the rotor lag of hil_sim's default
    n_grid = math.prod(len(vals) for _, _, vals in spec.grid)
    total = len(spec.scenarios) * n_grid * len(spec.controllers) * spec.count
    if total > MAX_RUNS:
        raise SpecError(f"{spec.source}: {len(spec.scenarios)} scenarios x {n_grid} grid points x "
                        f"{len(spec.controllers)} controllers x {spec.count} samples = {total:.3g} runs: expected at "
                        f"most {MAX_RUNS} (the plan holds every run's scenario in memory; split the campaign)")
    if thrusters is not None:
        lo, hi, unit, why = OPTION_LIMITS["thruster_tau"]
        if not (_is_num(thrusters) and lo <= thrusters <= hi):
            raise _fail(spec.source, "campaign.thrusters", thrusters, f"{lo:g} to {hi:g} {unit} ({why})")
    grid_points = list(itertools.product(*[vals for _, _, vals in spec.grid])) or [()]
    runs: list[RunInput] = []
    seen: dict[str, int] = {}
    for label, _where, raw in spec.scenarios:
        base = copy.deepcopy(raw)
        for path, parts, v in spec.set_values:
            set_path(base, parts, copy.deepcopy(v), spec.source, f"set.{path}")
        if spec.duration is not None:
            base["duration"] = float(spec.duration)
        samples = []
        for i in range(spec.count):
            vals: list[tuple[Param, Any]] = []
            cols: dict[str, Any] = {}
            for p in spec.params:
                v, col = draw_param(p, spec.seed, label, i)
                vals.append((p, v))
                cols.update(col)
            samples.append((vals, cols))
        for gp in grid_points:
            gcols = {f"grid.{path}": v for (path, _, _), v in zip(spec.grid, gp)}
            for ctl in spec.controllers:
                for i, (vals, scols) in enumerate(samples):
                    d = copy.deepcopy(base)
                    if not any(path == "seed" for path, _, _ in spec.set_values):
                        d["seed"] = derived_seed(spec.seed, label, i)
                    for (path, parts, _), v in zip(spec.grid, gp):
                        set_path(d, parts, copy.deepcopy(v), spec.source, f"grid.{path}")
                    for p, v in vals:
                        if p.op != "set":
                            b = get_path(d, p.parts)
                            if not _is_num(b):
                                raise _fail(spec.source, f"sample.params.{p.path}.op", p.op,
                                            f"a numeric base value to {p.op} (the scenario has {b!r} there)")
                            v = b * v if p.op == "scale" else b + v
                        set_path(d, p.parts, v, spec.source, f"sample.params.{p.path}")
                    if ctl.told is not None:
                        d.setdefault("disturbance", {})["told"] = ctl.told
                    d.setdefault("name", label)
                    idx = len(runs)
                    try:
                        scn = scenarios.from_dict(d, src=f"{spec.source} (scenario {label}, run {idx})")
                        check_scenario(scn)  # the run's own limits (its duration, plant steps, reference)
                    except (ScenarioError, InputError) as exc:
                        raise SpecError(str(exc)) from None
                    ri = RunInput(index=idx, key="", backend=backend, scenario_label=label, scenario=d,
                                  controller=ctl.name, label=ctl.label, mode=ctl.mode, precision=precision,
                                  thrusters=None if thrusters is None else float(thrusters), sample=i,
                                  columns={**gcols, **scols, "seed": d.get("seed")})
                    ri.key = run_key(ri.identity())
                    if ri.key in seen:
                        raise SpecError(f"{spec.source}: runs {seen[ri.key]} and {idx} have the same input "
                                        "(two grid values or controllers that are the same); expected distinct runs")
                    seen[ri.key] = idx
                    runs.append(ri)
    return runs


def check_controllers(spec: Spec, runs: list[RunInput]) -> None:
    """Build each distinct controller configuration once, so that settings the C library
    rejects (a horizon above its maximum, ...) stop the campaign before it starts."""
    from . import sil

    done: set[str] = set()
    for r in runs:
        ctl_part = r.scenario.get("controller", {})
        hil = r.backend in TARGET_BACKENDS
        k = canonical([r.controller, r.mode, r.precision, ctl_part, r.scenario.get("disturbance", {}),
                       r.scenario.get("trajectory") if hil else None])
        if k in done:
            continue
        done.add(k)
        scn = scenarios.from_dict(r.scenario, src=f"{spec.source} (scenario {r.scenario_label}, run {r.index})")
        try:
            ctl, _ = sil.build_controller(scn, r.controller, r.precision, r.mode)
            if hil:  # what the firmware would refuse, refused here, before any worker starts a firmware
                from hil_sim.fwview import firmware_parameters
                from hil_sim.runner import check_parameters

                from .native import Controller

                told = bool(scn.disturbance.told)
                check_parameters(scn, firmware_parameters(scn, ctl.ctl.settings,
                                                          Controller.default_settings(r.precision), told))
        except ScenarioError as exc:
            raise SpecError(str(exc)) from None


# ---------------------------------------------------------------------- run


def metrics_row(m: dict[str, Any] | None) -> dict[str, Any]:
    """The columns of a run's metrics (None where a run has none)."""
    nan = math.nan
    pe = (m or {}).get("position_error", {})
    row: dict[str, Any] = {
        "mean_error": pe.get("mean", nan),
        "max_error": pe.get("max", nan),
        "min_error": pe.get("min", nan),
        "rms_error": pe.get("rms", nan),
        "final_error": pe.get("final", nan),
    }
    ax = (m or {}).get("axis_error", {})
    for a in ("x", "y", "z", "theta", "psi"):
        row[f"rms_{a}"] = ax.get(a, {}).get("rms", nan)
    hv = (m or {}).get("hard_constraint_violations", {})
    row["hard_violations"] = int(hv["total"]) if "total" in hv else -1
    eff = (m or {}).get("control_effort", {})
    row["effort_tau_sq"] = float(sum(eff["integral_tau_sq"])) if "integral_tau_sq" in eff else nan
    qp = (m or {}).get("qp", {})
    for loop in ("outer", "inner"):
        q = qp.get(loop)
        row[f"qp_{loop}_iter_mean"] = q["iterations_mean"] if q else nan
        row[f"qp_{loop}_iter_max"] = int(q["iterations_max"]) if q else -1
        row[f"qp_{loop}_held"] = int(q["held"]) if q else -1
        row[f"qp_{loop}_not_optimal"] = int(sum(n for s, n in q["status"].items() if s != "optimal")) if q else -1
        row[f"qp_{loop}_slack_max"] = q["slack_max"] if q else nan
    return row


def run_one(inp: RunInput) -> dict[str, Any]:
    """Execute one run; returns {"key", "row", "timing"}. A run that breaks (non-finite
    values, the firmware stopping) gives a row with its ``error``; it is not raised."""
    import time

    t0, c0 = time.perf_counter(), time.process_time()
    error = None
    error_kind = None
    metrics = None
    scn = scenarios.from_dict(inp.scenario, src=f"run {inp.index} ({inp.scenario_label})")
    try:
        with np.errstate(all="ignore"):
            if inp.backend not in TARGET_BACKENDS:  # "sil": in process
                from . import sil

                r = sil.run(scn, inp.controller, precision=inp.precision, mode=inp.mode, thrusters=inp.thrusters)
                metrics = r.metrics
            else:
                from hil_sim.runner import HilConfig
                from hil_sim.runner import run as hil_run

                cfg = HilConfig(target=TARGET_BACKENDS[inp.backend], firmware=inp.firmware, precision=inp.precision,
                                thruster_time_constant=0.1 if inp.thrusters is None else inp.thrusters)
                h = hil_run(scn, cfg)
                metrics = h.metrics
                if h.error is not None:
                    error, error_kind = h.error, h.error_kind or "hil"
    except (RuntimeError, FloatingPointError, OverflowError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
        msg = str(exc)
        error = f"{type(exc).__name__}: {msg}"
        error_kind = "nan" if ("finite" in msg or "nan" in msg.lower()) else "exception"
    except Exception as exc:  # noqa: BLE001 - a HilError at set-up, or whatever else stops one run
        error = f"{type(exc).__name__}: {exc}"
        error_kind = getattr(exc, "kind", None) or "exception"
    row: dict[str, Any] = {
        "run_index": inp.index,
        "run_key": inp.key,
        "scenario": inp.scenario_label,
        "controller": inp.label,
        "controller_name": inp.controller,
        "mode": inp.mode,
        "told": bool(inp.scenario.get("disturbance", {}).get("told", True)) and inp.controller == "dlmpc",
        "backend": inp.backend,
        "precision": inp.precision,
        "thrusters": inp.thrusters,
        "duration": float(scn.duration),
        "sample": inp.sample,
        **inp.columns,
        **metrics_row(metrics),
        "error": error,
        "error_kind": error_kind,
        "input": canonical(inp.identity()),
    }
    # cpu_s / wall_s below 1: the run waited for a core (a loaded machine), not for the engine
    return {"key": inp.key, "row": row,
            "timing": {"wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}}


# ------------------------------------------------------------------ failure


FAIL_FLAGS = ("fail_run", "fail_nan", "fail_runaway", "fail_constraint", "fail_held_qp", "fail_error")


def failure_flags(row: Mapping[str, Any], failure: Mapping[str, float | None]) -> dict[str, Any]:
    """The failure flags of a row under the spec's thresholds (docs/campaigns.md, "Failed runs")."""
    nan_metric = any(isinstance(row.get(k), float) and math.isnan(row[k])
                     for k in ("mean_error", "max_error", "final_error"))
    flags = {
        "fail_run": row.get("error") is not None and row.get("error_kind") != "nan",
        "fail_nan": row.get("error_kind") == "nan" or (row.get("error") is None and nan_metric),
        "fail_runaway": _gt(row.get("max_error"), failure["runaway"]),
        "fail_constraint": (row.get("hard_violations") or 0) > 0,
        "fail_held_qp": failure["held_qp"] is not None
        and max(row.get("qp_outer_held", -1), 0) + max(row.get("qp_inner_held", -1), 0) > failure["held_qp"],
        "fail_error": _gt(row.get("mean_error"), failure["mean_error"]) or _gt(row.get("max_error"), failure["max_error"]),
    }
    reasons = [k[5:] for k in FAIL_FLAGS if flags[k]]
    flags["failed"] = bool(reasons)
    flags["failure"] = ",".join(reasons) if reasons else None
    return flags


def _gt(v: Any, limit: float | None) -> bool:
    return limit is not None and isinstance(v, (int, float)) and not math.isnan(v) and v > limit
