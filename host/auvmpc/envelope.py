"""Seeded random scenarios across the operating envelope, and the run summary
the envelope test and benchmark judge them by (docs/mpc.md, "Envelope").

Each sampled case is a plain scenario dict (what a TOML scenario file parses
to, :func:`auvmpc.scenarios.from_dict` validates it), so a failing case can be
written out and flown again with ``python -m auvmpc sil --scenario FILE``:

* a trajectory: a spiral (random radius 8-20 m, turn rate 0.015-0.04 rad/s,
  within the paper's yaw-rate limit of 0.05 rad/s, climb and centre), a
  lawnmower survey (waypoints: random leg length, spacing, number of legs,
  speed and orientation) or station keeping (random point and heading);
* a start 5-50 m from the reference's first point in a random direction
  (at most 30 deg below or above the horizontal), any heading, at rest (a
  path, waypoints or station, starts at the vehicle's pose and leads to its
  first point: docs/scenarios.md; a station case lasts until that path has
  ended plus the settle window, so that its settled error is the station's);
* a current up to 0.4 m/s: a constant part in a random horizontal direction
  and, in half of the cases, a Gauss-Markov part (stationary sigma up to
  0.05 m/s, time constant 20-120 s) around it; told to the controller or not;
* a plant whose mass, inertias and damping are off from the controller's
  model by up to +-20 % (each factor drawn on its own);
* in ``NAV_SHARE`` of the cases, a ``[navigation]`` table (auvmpc.navigation):
  white noise of a DVL-aided INS with a depth sensor, each sigma drawn in
  ``NAV_RANGES`` (position 2-6 cm per axis, depth 1-2 cm, pitch 0.1-0.3 deg,
  yaw 0.2-0.5 deg, velocity 0.5-1.5 cm/s, rates 0.001-0.003 rad/s), an update
  rate of 5 or 10 Hz and a latency of 0-0.1 s (whole plant steps). These draws
  come from a stream of their own, so the rest of a case is what it was
  before navigation was added.

Case ``i`` of seed ``s`` depends only on (s, i): adding cases never changes
the earlier ones.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import plant as pl
from . import scenarios, sil
from .trajectories import Path as PathRef

TRAJECTORIES = ("spiral", "waypoints", "station")
#: The envelope's ranges (docs/mpc.md).
OFFSET_RANGE = (5.0, 50.0)  # m
CURRENT_MAX = 0.4  # m/s, constant part plus three Gauss-Markov sigmas at most
MISMATCH = 0.2  # plant parameters within +-20 % of the controller's model
#: Share of the cases that carry a [navigation] table.
NAV_SHARE = 0.4
#: Ranges of the navigation noise's standard deviations (drawn uniformly, per axis).
NAV_RANGES: dict[str, Any] = {
    "position_sigma": (0.02, 0.06),  # m, north and east
    "depth_sigma": (0.01, 0.02),  # m
    "attitude_sigma": ((0.0017, 0.0052), (0.0035, 0.0087)),  # rad, pitch 0.1-0.3 deg, yaw 0.2-0.5 deg
    "velocity_sigma": (0.005, 0.015),  # m/s, u v w
    "rate_sigma": (0.001, 0.003),  # rad/s, q r
}
NAV_RATES_HZ = (5.0, 10.0)
NAV_LATENCY_MAX = 0.1  # s
#: Seed stream of the navigation draws ("envn").
_NAV_STREAM = 0x656E766E


def navigation(seed: int, index: int, dt: float = 0.05) -> dict[str, Any] | None:
    """The [navigation] table of case ``index`` of ``seed``, or None (a true-state case)."""
    rng = np.random.default_rng([int(seed), int(index), _NAV_STREAM])
    if rng.random() >= NAV_SHARE:
        return None
    r = NAV_RANGES

    def u(lo_hi: tuple[float, float], n: int) -> list[float]:
        return [float(rng.uniform(*lo_hi)) for _ in range(n)]

    return {
        "position_sigma": u(r["position_sigma"], 2),
        "depth_sigma": float(rng.uniform(*r["depth_sigma"])),
        "attitude_sigma": [float(rng.uniform(*r["attitude_sigma"][0])), float(rng.uniform(*r["attitude_sigma"][1]))],
        "velocity_sigma": u(r["velocity_sigma"], 3),
        "rate_sigma": u(r["rate_sigma"], 2),
        "rate_hz": float(NAV_RATES_HZ[int(rng.integers(len(NAV_RATES_HZ)))]),
        "latency": float(round(round(rng.uniform(0.0, NAV_LATENCY_MAX) / dt) * dt, 9)),
    }


def _unit(rng: np.random.Generator, max_elevation: float) -> np.ndarray:
    az = rng.uniform(-math.pi, math.pi)
    el = rng.uniform(-max_elevation, max_elevation)
    return np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def lawnmower(origin, heading: float, leg: float, spacing: float, legs: int, depth: float) -> list[list[float]]:
    """Waypoints of a lawnmower survey: ``legs`` parallel legs of ``leg`` m, ``spacing`` m apart."""
    u = np.array([math.cos(heading), math.sin(heading), 0.0])
    v = np.array([-math.sin(heading), math.cos(heading), 0.0])
    o = np.array([float(origin[0]), float(origin[1]), 0.0])
    pts = []
    for k in range(legs):
        a = o + k * spacing * v
        b = a + leg * u
        pts += [a, b] if k % 2 == 0 else [b, a]
    return [[float(x) for x in p[:2]] + [float(depth)] for p in pts]


def _trajectory(rng: np.random.Generator, kind: str) -> tuple[dict[str, Any], np.ndarray, float]:
    """(trajectory table, start point, time the path needs)."""
    if kind == "spiral":
        # turn rate at most 0.04 rad/s: within the paper's yaw-rate limit of 0.05 rad/s
        radius = rng.uniform(8.0, 20.0)
        omega = rng.uniform(0.015, 0.04) * (1.0 if rng.random() < 0.5 else -1.0)
        center = [rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0.0, 20.0)]
        table = {"type": "spiral", "radius": radius, "omega": omega, "z_rate": rng.uniform(-0.05, 0.05),
                 "center": center}
        start = np.array([center[0], center[1] + radius, center[2]])
        return table, start, 0.0
    if kind == "station":
        pos = [rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(0.0, 20.0)]
        table = {"type": "station", "position": pos, "theta": 0.0, "psi": rng.uniform(-math.pi, math.pi)}
        return table, np.array(pos), 0.0
    leg, spacing = rng.uniform(15.0, 30.0), rng.uniform(5.0, 10.0)
    legs = int(rng.integers(2, 4))
    speed = rng.uniform(0.3, 0.6)
    pts = lawnmower([rng.uniform(-20, 20), rng.uniform(-20, 20)], rng.uniform(-math.pi, math.pi), leg, spacing,
                    legs, rng.uniform(0.0, 20.0))
    length = sum(float(np.linalg.norm(np.subtract(b, a))) for a, b in itertools.pairwise(pts))
    table = {"type": "waypoints", "points": pts, "speed": speed, "blend": 2.0}
    return table, np.array(pts[0]), length / speed


def sample(seed: int, index: int, duration: float = 150.0, settle: float = 40.0,
           kinds: tuple[str, ...] = TRAJECTORIES) -> dict[str, Any]:
    """Scenario dict of case ``index`` of ``seed``: errors count over the last ``settle`` s."""
    rng = np.random.default_rng([int(seed), int(index)])
    kind = kinds[int(rng.integers(len(kinds)))]
    traj, start, _ = _trajectory(rng, kind)
    offset = rng.uniform(*OFFSET_RANGE)
    p0 = start + offset * _unit(rng, math.radians(30.0))
    eta0 = [float(p0[0]), float(p0[1]), float(p0[2]), 0.0, float(rng.uniform(-math.pi, math.pi))]
    gm = None
    if rng.random() < 0.5:
        gm = {"sigma": float(rng.uniform(0.0, 0.05)), "time_constant": float(rng.uniform(20.0, 120.0))}
    room = CURRENT_MAX - (3.0 * gm["sigma"] if gm else 0.0)
    speed = rng.uniform(0.0, room)
    ang = rng.uniform(-math.pi, math.pi)
    current = [float(speed * math.cos(ang)), float(speed * math.sin(ang)), 0.0]
    vp = pl.VehicleParams()

    def off() -> float:
        return float(1.0 + rng.uniform(-MISMATCH, MISMATCH))

    fm, fd = off(), off()
    vehicle = {"m": vp.m * fm, "iy": vp.iy * off(), "iz": vp.iz * off(),
               "d_lin": [float(x) * fd for x in vp.d_lin], "d_quad": [float(x) * off() for x in vp.d_quad]}
    dist: dict[str, Any] = {"current_ned": current, "told": bool(rng.random() < 0.5)}
    if gm is not None:
        dist["gauss_markov"] = {"mean": [0.0, 0.0, 0.0], **gm}
    case: dict[str, Any] = {
        "name": f"envelope-{seed}-{index}",
        "description": f"envelope case {index} of seed {seed}: {kind}, start {offset:.1f} m off",
        "duration": float(duration),
        "metric_start": float(duration - settle),
        "seed": int(seed) * 1000 + int(index),
        "initial": {"eta": eta0, "nu": [0.0] * 5},
        "trajectory": traj,
        "disturbance": dist,
        "plant": {"vehicle": vehicle},
    }
    nav = navigation(seed, index)
    if nav is not None:
        case["navigation"] = nav
        case["description"] += ", navigation noise"
    if kind == "station":
        # the way to a station is a path from the start pose (turn in place, ramp up, cruise
        # at 0.5 m/s, ramp down, turn to the station's heading): the run lasts until the
        # path's end plus the settle window, so that the settled error is the station's
        t_end = path_duration(case)
        if t_end + settle > duration:
            case["duration"] = float(math.ceil(t_end + settle))
            case["metric_start"] = float(case["duration"] - settle)
    return case


def path_duration(case: dict[str, Any]) -> float:
    """Time the reference of a waypoint or station case takes from the start pose to its end, s
    (the C path's t_end; without the leash's waiting)."""
    scn = scenarios.from_dict(case, src=case.get("name", "<envelope>"))
    traj = scn.trajectory
    if not isinstance(traj, PathRef):
        raise TypeError(f"{case.get('name')}: not a waypoint or station case")
    traj.start(np.asarray(case["initial"]["eta"], dtype=float))
    return float(traj.duration)


def first_point(case: dict[str, Any]) -> np.ndarray:
    """The reference's first point (a spiral's start, a path's first waypoint, the station)."""
    t = case["trajectory"]
    if t["type"] == "waypoints":
        return np.asarray(t["points"][0], dtype=float)
    if t["type"] == "station":
        return np.asarray(t.get("position", [0.0, 0.0, 0.0]), dtype=float)
    scn = scenarios.from_dict(case, src=case.get("name", "<envelope>"))
    return np.asarray(scn.trajectory.eta(0.0)[:3], dtype=float)


def cases(n: int, seed: int = 1, **kw: Any) -> list[dict[str, Any]]:
    """The first ``n`` cases of ``seed``."""
    return [sample(seed, i, **kw) for i in range(n)]


@dataclass
class Outcome:
    """What a run of one case shows (errors in metres)."""

    name: str
    controller: str
    trajectory: str
    offset: float  # initial distance from the reference
    settled_mean: float  # mean position error over the settle window (the last `settle` s)
    settled_max: float
    max_error: float  # over the whole run
    runaway: bool  # max_error > offset + RUNAWAY_MARGIN or no finite output
    held: int  # samples with a held input (either loop)
    fallback: int  # samples in the fallback (either loop)
    failed_run_max: int  # longest run of consecutive failed solves (either loop)
    violations: int  # hard-constraint violations
    nonfinite: bool
    noisy: bool = False  # the case has a [navigation] table


#: A run is a runaway when it ever gets this much further from the reference than it started (m).
#: A path (waypoints, station) starts at the vehicle's pose, so there it is this far at all.
RUNAWAY_MARGIN = 5.0
PATHS = ("waypoints", "station")


def run_case(case: dict[str, Any], controller: str = "dlmpc", precision: str = "double",
             estimate: bool | None = None) -> Outcome:
    """Fly one case with one controller (SIL, the host's default preset). estimate: as sil.run's
    (None: the designed MPC flies the estimator's estimate in the cases with navigation noise; True:
    in every case, a noise-free one's exact state fused at every plant step)."""
    scn = scenarios.from_dict(case, src=case.get("name", "<envelope>"))
    p0 = np.asarray(case["initial"]["eta"][:3], dtype=float)
    offset = float(np.linalg.norm(p0 - first_point(case)))
    kind = case["trajectory"]["type"]
    noisy = "navigation" in case
    try:
        r = sil.run(scn, controller, precision=precision, estimate=estimate)
    except RuntimeError as exc:
        if "non-finite" not in str(exc):
            raise
        return Outcome(case["name"], controller, kind, offset, math.inf, math.inf, math.inf, True, 0, 0, 0, 0, True, noisy)
    e = np.linalg.norm(r.log["eta"][:, :3] - r.log["eta_d"][:, :3], axis=1)
    m = r.metrics
    qp = m.get("qp", {})
    loops = [qp[k] for k in ("outer", "inner") if k in qp]
    finite = bool(np.isfinite(r.log["eta"]).all() and np.isfinite(r.log["tau_samples"]).all())
    max_error = float(e.max()) if finite else math.inf
    return Outcome(
        name=case["name"],
        controller=controller,
        trajectory=kind,
        offset=offset,
        settled_mean=float(m["position_error"]["mean"]),
        settled_max=float(m["position_error"]["max"]),
        max_error=max_error,
        runaway=(not finite) or max_error > (RUNAWAY_MARGIN if kind in PATHS else offset + RUNAWAY_MARGIN),
        held=int(sum(lp["held"] for lp in loops)),
        fallback=int(sum(lp.get("fallback", 0) for lp in loops)),
        failed_run_max=int(max([lp.get("failed_run_max", 0) for lp in loops] or [0])),
        violations=int(m["hard_constraint_violations"]["total"]),
        nonfinite=not finite,
        noisy=noisy,
    )


def table(outcomes: list[Outcome]) -> dict[str, dict[str, float]]:
    """Per controller: median, 95th percentile and worst settled error (mean over the window),
    runaways, held and fallback samples, runs with a held input."""
    out: dict[str, dict[str, float]] = {}
    for name in sorted({o.controller for o in outcomes}):
        rows = [o for o in outcomes if o.controller == name]
        s = np.array([o.settled_mean for o in rows])
        out[name] = {
            "runs": len(rows),
            "median": float(np.median(s)),
            "p95": float(np.percentile(s, 95)),
            "worst": float(s.max()),
            "runaways": int(sum(o.runaway for o in rows)),
            "held_samples": int(sum(o.held for o in rows)),
            "runs_with_held": int(sum(o.held > 0 for o in rows)),
            "fallback_samples": int(sum(o.fallback for o in rows)),
            "violations": int(sum(o.violations for o in rows)),
        }
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"to_toml: cannot write {v!r}")


def to_toml(case: dict[str, Any]) -> str:
    """A scenario dict (nested tables of numbers, strings, booleans and lists) as a TOML
    file's text, so that a case can be saved and flown again (``tomllib`` reads it back
    to the same dict)."""
    lines: list[str] = []

    def table(prefix: str, d: dict[str, Any]) -> None:
        subs = [(k, v) for k, v in d.items() if isinstance(v, dict)]
        if prefix:
            lines.append(f"[{prefix}]")
        for k, v in d.items():
            if not isinstance(v, dict):
                lines.append(f"{k} = {_toml_value(v)}")
        for k, v in subs:
            lines.append("")
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", case)
    return "\n".join(lines) + "\n"
