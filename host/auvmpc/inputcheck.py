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


class InputError(ValueError):
    """A bad input: the message is the one line to print."""


def _num(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def check_scenario(scn, duration: float | None = None) -> None:
    """Raise InputError when the run of scn (for duration, default its own) is not sensible."""
    src = scn.source
    dur = scn.duration if duration is None else _num(duration)
    if not (math.isfinite(dur) and dur > 0):
        raise InputError(f"{src}: duration = {dur!r}: expected a finite number of seconds > 0")
    dt = _num(scn.dt)
    if not (math.isfinite(dt) and dt >= MIN_DT):
        raise InputError(f"{src}: key 'plant.dt' = {scn.dt!r}: expected at least {MIN_DT:g} s")
    steps = dur / dt
    if steps > MAX_PLANT_STEPS:
        raise InputError(
            f"{src}: duration {dur:g} s at plant.dt {dt:g} s is {steps:.3g} plant steps: expected at most "
            f"{MAX_PLANT_STEPS} (about {steps * 60 * 8 / 2**30:.3g} GiB of log; shorten the duration)")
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
