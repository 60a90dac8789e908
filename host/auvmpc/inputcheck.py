"""Checks of a run's inputs before anything is allocated or started.

Both command lines (``python -m auvmpc sil`` and ``python -m hil_sim``) call
these after loading the scenario and before the run, so that a bad value gets
one line naming the file, the key, the value and what was expected (exit 2),
never a traceback, a huge allocation, an orphaned firmware process or a run
that "succeeds" with NaN metrics. The limits are physical or practical ones,
documented in docs/reliability.md ("Bad input of the command lines").
"""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

# Plant steps of one run at most: the logs hold about 60 doubles per step
# (about 240 MB at this limit); the paper's run is 4 000.
MAX_PLANT_STEPS = 500_000
MIN_DT = 1e-4  # s
MAX_CURRENT = 10.0  # m/s, each component (the firmware refuses more)
MAX_POSITION = 1e5  # m, |eta[0..2]| (the firmware's navigation limit)
MAX_SPEED = 20.0  # m/s, |nu[0..2]|
MAX_RATE = 10.0  # rad/s, |nu[3..4]|
MAX_ANGLE = 100.0  # rad, |eta[3..4]| (psi may be unwrapped; theta is checked by the scenario)
#: The control step a controller table does not set (the C library's default), s.
DEFAULT_TS = 0.5
#: An ESC status older than this counts as stale in the firmware (AUVMPC_CAN_LINK_ESC_STALE_US), s.
ESC_STALE_S = 2.0
#: Largest nesting of arrays and tables in a scenario or spec file (the deepest real one has 3).
MAX_NESTING = 16
#: The speed and rate up to which the plant's explicit RK4 step must be stable (see check_vehicle).
RK4_SPEED, RK4_RATE = 2.0, 1.0  # m/s, rad/s
#: Real-axis stability bound of the classic RK4 step: |lambda dt| below 2.785.
RK4_BOUND = 2.78

# Limits of a scenario's numeric keys: dotted key -> (low, high, unit, why). A list value is checked
# element by element; a key absent from the file is not checked (its default is within). The types
# and signs are checked earlier by auvmpc.scenarios' schema; these are the ranges that make physical
# sense and that every target (the float firmware included) can represent. Add a key here when you
# add it to the schema (docs/scenarios.md, "Limits").
SCENARIO_LIMITS: dict[str, tuple[float, float, str, str]] = {
    "disturbance.random_sigma": (0.0, 2.0, "m/s", "five standard deviations within the 10 m/s current limit"),
    "disturbance.random_hold": (MIN_DT, 1e6, "s", "a hold of at least a plant step"),
    "disturbance.gauss_markov.sigma": (0.0, 2.0, "m/s", "five standard deviations within the 10 m/s current limit"),
    "disturbance.gauss_markov.time_constant": (MIN_DT, 1e9, "s", "a time constant of at least a plant step"),
    "navigation.position_sigma": (0.0, 100.0, "m", "noise far inside the firmware's 1e5 m navigation limit"),
    "navigation.depth_sigma": (0.0, 100.0, "m", "noise far inside the firmware's 1e5 m navigation limit"),
    "navigation.attitude_sigma": (0.0, 0.5, "rad", "pitch noise that keeps the pitch away from +-pi/2"),
    "navigation.velocity_sigma": (0.0, 4.0, "m/s", "five standard deviations within the firmware's 20 m/s"),
    "navigation.rate_sigma": (0.0, 2.0, "rad/s", "five standard deviations within the firmware's 10 rad/s"),
    "navigation.rate_hz": (0.1, 1e4, "Hz", "a solution at least every 10 s (at most one per plant step)"),
    "navigation.latency": (0.0, 10.0, "s", "a solution at most 10 s old"),
    # the trajectory keys the firmware carries as parameters take its parameter ranges (SPI_*, MIS_*;
    # tests/python/test_cli_inputs.py compares them with the firmware's table)
    "trajectory.radius": (1e-3, 1000.0, "m", "the firmware's SPI_RADIUS"),
    "trajectory.omega": (-1.0, 1.0, "rad/s", "the firmware's SPI_OMEGA"),
    "trajectory.z_rate": (-5.0, 5.0, "m/s", "the firmware's SPI_VZ"),
    "trajectory.center": (-1e4, 1e4, "m", "the firmware's SPI_CX, SPI_CY, SPI_Z0"),
    "trajectory.points": (-MAX_POSITION, MAX_POSITION, "m", "the firmware's navigation limit"),
    "trajectory.position": (-MAX_POSITION, MAX_POSITION, "m", "the firmware's navigation limit"),
    "trajectory.speed": (0.01, 5.0, "m/s", "the firmware's MIS_SPEED"),
    "trajectory.accel": (1e-3, 10.0, "m/s^2", "the firmware's MIS_ACCEL"),
    "trajectory.jerk": (1e-3, 100.0, "m/s^3", "the firmware's MIS_JERK"),
    "trajectory.yaw_rate": (1e-3, 1.0, "rad/s", "the firmware's MIS_YAWRATE"),
    "trajectory.pitch_rate": (1e-3, 1.0, "rad/s", "the firmware's MIS_PITCHRATE"),
    "trajectory.blend": (0.0, 100.0, "m", "the firmware's MIS_BLEND"),
    "trajectory.leash": (0.0, 1000.0, "m", "the firmware's MIS_LEASH"),
    "trajectory.start_time": (0.0, 1e6, "s", "a start within the longest run"),
    "trajectory.psi": (-7.0, 7.0, "rad", "the yaw a firmware mission item takes, more than a turn each way"),
    "plant.vehicle.m": (1.0, 1e6, "kg", "a vehicle of 1 kg to 1000 t"),
    "plant.vehicle.iy": (1e-3, 1e8, "kg m^2", "an inertia the float firmware can represent well"),
    "plant.vehicle.iz": (1e-3, 1e8, "kg m^2", "an inertia the float firmware can represent well"),
    "plant.vehicle.x_udot": (-1e6, 0.0, "kg", "an added mass of at most 1000 t"),
    "plant.vehicle.y_vdot": (-1e6, 0.0, "kg", "an added mass of at most 1000 t"),
    "plant.vehicle.z_wdot": (-1e6, 0.0, "kg", "an added mass of at most 1000 t"),
    "plant.vehicle.m_qdot": (-1e8, 0.0, "kg m^2", "an added inertia the float firmware can represent well"),
    "plant.vehicle.n_rdot": (-1e8, 0.0, "kg m^2", "an added inertia the float firmware can represent well"),
    "plant.vehicle.d_lin": (0.0, 1e7, "N s/m", "damping the float firmware can represent well"),
    "plant.vehicle.d_quad": (0.0, 1e7, "N s^2/m^2", "damping the float firmware can represent well"),
    "plant.vehicle.w_gml": (0.0, 1e8, "N m", "a restoring moment the float firmware can represent well"),
}
# the controller's model takes the same vehicle limits
for _k in [k for k in SCENARIO_LIMITS if k.startswith("plant.vehicle.")]:
    SCENARIO_LIMITS["controller.vehicle." + _k.removeprefix("plant.vehicle.")] = SCENARIO_LIMITS[_k]

# Limits of the command lines' numeric options: name -> (low, high, unit, why). One table for
# `auvmpc sil` and `hil_sim` (the thruster lag is --thrusters in one and --thruster-tau in the other).
OPTION_LIMITS: dict[str, tuple[float, float, str, str]] = {
    "thruster_tau": (0.0, 10.0, "s", "a thruster time constant of at most 10 s"),
    "esc_rate": (1.0 / ESC_STALE_S, 1000.0, "Hz",
                 f"an esc.Status at least every {ESC_STALE_S:g} s, when the firmware counts an ESC stale"),
    "step_timeout": (0.01, 3600.0, "s", "a wait of 10 ms to an hour"),
}


class InputError(ValueError):
    """A bad input: the message is the one line to print."""


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else repr(v)


def _lookup(data: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(data, dict) or part not in data:
            return None
        data = data[part]
    return data


def check_limits(src: str, data: dict[str, Any], limits: dict[str, tuple[float, float, str, str]] | None = None
                 ) -> None:
    """Every key of ``limits`` (default SCENARIO_LIMITS) that ``data`` has, within its range."""
    for key, (lo, hi, unit, why) in (SCENARIO_LIMITS if limits is None else limits).items():
        value = _lookup(data, key)
        if value is None:
            continue
        flat = value if isinstance(value, list) else [value]
        flat = [x for row in flat for x in (row if isinstance(row, list) else [row])]
        for x in flat:
            v = _num(x)
            if not (math.isfinite(v) and lo <= v <= hi):
                at = "" if not isinstance(value, list) else f" (element {_fmt(x)})"
                raise InputError(f"{src}: key '{key}' = {_fmt(value)}{at}: expected {lo:g} to {hi:g} {unit} "
                                 f"({why})")


def check_option(option: str, name: str, value: float | None) -> None:
    """A numeric command-line option within OPTION_LIMITS[name] (None: not given)."""
    if value is None:
        return
    lo, hi, unit, why = OPTION_LIMITS[name]
    v = _num(value)
    if not (math.isfinite(v) and lo <= v <= hi):
        raise InputError(f"{option} {_fmt(value)}: expected {lo:g} to {hi:g} {unit} ({why})")


def control_step(scn) -> float:
    """The control step ts of the scenario's designed MPC (its [controller.dlmpc] table or the default)."""
    ts = _num(scn.controller_settings.get("dlmpc", {}).get("ts", DEFAULT_TS))
    return ts if math.isfinite(ts) and ts > 0 else DEFAULT_TS


#: Largest added mass (inertia) of an axis, in rigid-body masses (inertias) of that axis.
MAX_ADDED_MASS_RATIO = 10.0


def check_vehicle(src: str, key: str, v: Any, dt: float) -> None:
    """A vehicle (plant.vehicle's fields: m, iy, iz, the added masses, d_lin, d_quad, w_gml) the
    plant's explicit RK4 step at dt can integrate.

    Damping decays each axis at lambda = (d_lin + 2 d_quad |v|) / M (M: mass plus added mass), up to
    RK4_SPEED and RK4_RATE; the classic RK4 step is stable for lambda dt below 2.785 on the real axis
    (and for the restoring moment's oscillation, sqrt(w_gml / M_q) dt below 2.8). The added mass of
    an axis is at most MAX_ADDED_MASS_RATIO rigid-body masses: beyond, the Coriolis coupling between
    axes of very different masses is as stiff. Past either, a run blows up to NaN within steps."""
    names = ("surge", "sway", "heave", "pitch", "yaw")
    mass = v.mass_diag
    rigid = (v.m, v.m, v.m, v.iy, v.iz)
    added = (v.x_udot, v.y_vdot, v.z_wdot, v.m_qdot, v.n_rdot)
    fields = ("x_udot", "y_vdot", "z_wdot", "m_qdot", "n_rdot")
    for k in range(5):
        if -float(added[k]) > MAX_ADDED_MASS_RATIO * float(rigid[k]):
            raise InputError(
                f"{src}: key '{key}.{fields[k]}' = {float(added[k]):g}: expected an added {'mass' if k < 3 else 'inertia'} "
                f"of at most {MAX_ADDED_MASS_RATIO:g} times the rigid body's ({float(rigid[k]):g}), i.e. >= "
                f"{-MAX_ADDED_MASS_RATIO * float(rigid[k]):g} (beyond, the plant's RK4 step at plant.dt is unstable)")
        speed = RK4_SPEED if k < 3 else RK4_RATE
        lam = (float(v.d_lin[k]) + 2.0 * float(v.d_quad[k]) * speed) / float(mass[k])
        if not (math.isfinite(lam) and lam * dt <= RK4_BOUND):
            raise InputError(
                f"{src}: [{key}] {names[k]} damping d_lin {float(v.d_lin[k]):g}, d_quad {float(v.d_quad[k]):g} over "
                f"mass {float(mass[k]):g} decays at {lam:.3g} /s at {speed:g} {'m/s' if k < 3 else 'rad/s'}: "
                f"expected at most {RK4_BOUND / dt:.3g} /s (the RK4 step of plant.dt = {dt:g} s is stable up to "
                f"{RK4_BOUND} / dt; lower the damping or plant.dt)")
    om = math.sqrt(max(float(v.w_gml), 0.0) / float(mass[3]))
    if not (math.isfinite(om) and om * dt <= RK4_BOUND):
        raise InputError(f"{src}: [{key}] w_gml {float(v.w_gml):g}: the pitch oscillates at {om:.3g} rad/s: expected at "
                         f"most {RK4_BOUND / dt:.3g} rad/s (the RK4 step of plant.dt = {dt:g} s)")


def check_scenario(scn, duration: float | None = None) -> None:
    """Raise InputError when the run of scn (for duration, default its own) is not sensible."""
    src = scn.source
    dur = scn.duration if duration is None else _num(duration)
    if not (math.isfinite(dur) and dur > 0):
        raise InputError(f"{src}: duration = {dur!r}: expected a finite number of seconds > 0")
    ts = control_step(scn)
    if dur < ts:
        raise InputError(f"{src}: duration = {_fmt(dur)} s: expected at least one control step (ts = {ts:g} s)")
    if scn.navigation is not None and scn.navigation.latency_steps * _num(scn.dt) > dur:
        raise InputError(f"{src}: key 'navigation.latency' = {scn.navigation.latency_steps * scn.dt:g}: expected at "
                         f"most the duration ({dur:g} s): no solution would arrive")
    dt = _num(scn.dt)
    if not (math.isfinite(dt) and dt >= MIN_DT):
        raise InputError(f"{src}: key 'plant.dt' = {scn.dt!r}: expected at least {MIN_DT:g} s")
    steps = dur / dt
    if steps > MAX_PLANT_STEPS:
        size = f"about {steps * 60 * 8 / 2**30:.3g} GiB of log" if math.isfinite(steps) else "no end"
        count = f"{steps:.3g}" if math.isfinite(steps) else "more than 1e308"
        raise InputError(
            f"{src}: duration {dur:g} s at plant.dt {dt:g} s is {count} plant steps: expected at most "
            f"{MAX_PLANT_STEPS} ({size}; shorten the duration)")
    for i, v in enumerate(scn.eta0):
        lim = MAX_POSITION if i < 3 else MAX_ANGLE
        if not (math.isfinite(v) and abs(v) <= lim):
            raise InputError(f"{src}: key 'initial.eta' [{i}] = {v!r}: expected a finite value within +-{lim:g}")
    for i, v in enumerate(scn.nu0):
        lim = MAX_SPEED if i < 3 else MAX_RATE
        if not (math.isfinite(v) and abs(v) <= lim):
            raise InputError(f"{src}: key 'initial.nu' [{i}] = {v!r}: expected a finite value within +-{lim:g}")
    d = scn.disturbance
    for i, v in enumerate(d.current_ned):
        if not (math.isfinite(v) and abs(v) <= MAX_CURRENT):
            raise InputError(f"{src}: key 'disturbance.current_ned' [{i}] = {v!r}: expected a finite speed "
                             f"within +-{MAX_CURRENT:g} m/s")
    if not (math.isfinite(d.random_sigma) and 0 <= d.random_sigma <= MAX_CURRENT):
        raise InputError(f"{src}: key 'disturbance.random_sigma' = {d.random_sigma!r}: expected 0 to "
                         f"{MAX_CURRENT:g} m/s")
    if not (math.isfinite(d.random_hold) and d.random_hold > 0):
        raise InputError(f"{src}: key 'disturbance.random_hold' = {d.random_hold!r}: expected a number of s > 0")
    gm = d.gauss_markov
    if gm is not None:
        for i, v in enumerate(gm.mean):
            if not (math.isfinite(v) and abs(v) <= MAX_CURRENT):
                raise InputError(f"{src}: key 'disturbance.gauss_markov.mean' [{i}] = {v!r}: expected within "
                                 f"+-{MAX_CURRENT:g} m/s")
        if not (math.isfinite(gm.sigma) and 0 <= gm.sigma <= MAX_CURRENT):
            raise InputError(f"{src}: key 'disturbance.gauss_markov.sigma' = {gm.sigma!r}: expected 0 to "
                             f"{MAX_CURRENT:g} m/s")
        if not (math.isfinite(gm.time_constant) and gm.time_constant > 0):
            raise InputError(f"{src}: key 'disturbance.gauss_markov.time_constant' = {gm.time_constant!r}: "
                             "expected a number of s > 0")
    # The reference along the run: finite and within the navigation limits.
    for t in (0.0, dur / 2, dur):
        with np.errstate(all="ignore"):
            eta = scn.trajectory.eta(t)
        if not all(math.isfinite(float(v)) for v in eta) or max(abs(float(v)) for v in eta[:3]) > MAX_POSITION:
            raise InputError(f"{src}: [trajectory]: the reference at t = {t:g} s is {list(map(float, eta))}: "
                             f"expected finite positions within +-{MAX_POSITION:g} m")


def check_output_file(option: str, path: str | None) -> None:
    """An output file option (--json, --tlog): not a folder, its folder creatable."""
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{option} {path}: is a folder: expected a file name")
    parent = p.parent if str(p.parent) else Path(".")
    q = parent
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise InputError(f"{option} {path}: {q} is a file: expected a folder there")
    if not os.access(q, os.W_OK):
        raise InputError(f"{option} {path}: cannot write into {q}")


def probe_output_file(option: str, path: str | None) -> None:
    """Try writing an output file before the run (and leave it as it was), so that one that cannot be
    written (a full disk, /dev/full, a read-only file) is refused up front, not after the run.

    A regular file (or a new one) gets one byte, synced, then is truncated back (a new one removed);
    a character device a write of zero bytes (what /dev/full refuses and /dev/null takes); anything
    else (a FIFO) is left alone."""
    if path is None:
        return
    p = Path(path)
    existed = p.exists()
    if not existed and not p.parent.is_dir():
        return  # a folder still to be made (check_output_file said it can be)
    if existed and not p.is_file() and not stat.S_ISCHR(p.stat().st_mode):
        return
    try:
        if existed and not p.is_file():
            fd = os.open(p, os.O_WRONLY | os.O_APPEND)
            try:
                os.write(fd, b"")
            finally:
                os.close(fd)
            return
        size = p.stat().st_size if existed else 0
        try:
            with p.open("ab") as f:
                f.write(b"\0")
                f.flush()
                os.fsync(f.fileno())
                f.truncate(size)
        finally:
            if not existed:
                p.unlink(missing_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write: {exc.strerror or exc}") from None


def write_output(option: str, path: str | Path, text: str) -> None:
    """Write an output file; an OSError (a full disk) becomes an InputError naming the option."""
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with p.open("w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write: {exc.strerror or exc}") from None


def check_output_dir(option: str, path: str | None) -> None:
    """An output folder option (--plot): a folder or a name that can become one."""
    if path is None:
        return
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{option} {path}: is a file: expected a folder")
    q = p
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise InputError(f"{option} {path}: {q} is a file: expected a folder there")
    if not os.access(q, os.W_OK):
        raise InputError(f"{option} {path}: cannot write into {q}")


def check_elf(option: str, path: str | None) -> None:
    """A firmware file: exists, executable for the POSIX target, and an ELF image."""
    if path is None:
        return
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{option} {path}: no such file: expected the firmware (an ELF file)")
    with p.open("rb") as f:
        magic = f.read(4)
    if magic != b"\x7fELF":
        raise InputError(f"{option} {path}: not an ELF file (starts with {magic!r}): expected the firmware build")
