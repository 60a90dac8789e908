"""Lockstep determinism under host load: the same run gives the same RawCommands with two
CPU-bound processes beside it, through the POSIX firmware (HIL, ODOMETRY every plant step) and the
Cortex-M4F image under QEMU (PIL, ODOMETRY every control step).

Before, the firmware judged the told current fresh by the host's wall clock (app.c cur_real_us), so a
slow host turned a told current into an untold one; now every decision of a lockstep run follows the
ODOMETRY clock (docs/protocol.md, "Clocks"). 40 s of paper-current, every command of the run compared.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from auvmpc import scenarios

from hil_sim.runner import HilConfig, run

REPO = Path(__file__).resolve().parents[2]
QEMU = shutil.which("qemu-system-arm")
DURATION = 40.0


@contextmanager
def cpu_hogs(n: int = 2):
    """n busy processes (ours, ended by their pids)."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield hogs
    finally:
        for h in hogs:
            h.kill()
            h.wait()


def _commands(target: str, firmware: str | None, every: int):
    scn = scenarios.load("paper-current")
    r = run(scn, HilConfig(target=target, firmware=firmware, duration=DURATION, odometry_every=every))
    assert r.error is None, r.error
    return r.log["cmd"], r.log["cmd_samples"], r.link


def _same_under_load(target: str, firmware: str | None, every: int) -> None:
    quiet, quiet_samples, _ = _commands(target, firmware, every)
    with cpu_hogs(2):
        loaded, loaded_samples, link = _commands(target, firmware, every)
    assert len(quiet_samples) == DURATION / 0.5
    assert np.abs(quiet_samples).max() > 100  # the run commands the thrusters
    np.testing.assert_array_equal(loaded_samples, quiet_samples)  # every control step
    np.testing.assert_array_equal(loaded, quiet)  # every plant step's command
    assert link["can"]["raw_command_tid_gaps"] == 0


def test_hil_same_raw_commands_with_two_cpu_hogs() -> None:
    _same_under_load("posix", None, 1)


@pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")
def test_pil_same_raw_commands_with_two_cpu_hogs() -> None:
    r = subprocess.run(["make", "-s", "firmware"], cwd=REPO, capture_output=True, text=True, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    _same_under_load("qemu", str(REPO / "build" / "mps2-an386" / "auvmpc-fw.elf"), 10)
