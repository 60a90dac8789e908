"""hil_sim through the POSIX firmware with navigation noise: the firmware's estimator
(app_nav.c, docs/estimator.md) gives the commands of SIL's, also across a 30 s stall of the host.

The stall: the host's loop (the progress callback, between two lockstep steps) sleeps 30 s, three
times FS_NAV_TMO; with the failsafe on the wall clock the firmware would zero the thrust and the
run would be invalid. FS_NAV_CLK = 1 (what hil_sim sets) judges silence on the control clock.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from auvmpc import scenarios

from hil_sim import HilConfig, run
from hil_sim.firmware import find_posix_firmware

DURATION = 25.0


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


@pytest.fixture(scope="module")
def ref():
    return run(scenarios.load("paper-none-nav"), HilConfig(target="sil", duration=DURATION))


def test_hil_with_navigation_noise_gives_the_commands_of_sil(fw, ref) -> None:
    scn = scenarios.load("paper-none-nav")
    r = run(scn, HilConfig(firmware=fw, duration=DURATION))
    assert r.error is None, r.error
    assert r.config["parameters"]["EST_ENABLE"] == 1.0 and r.config["parameters"]["FS_NAV_CLK"] == 1.0
    assert len(r.log["cmd_samples"]) == 50
    assert np.array_equal(r.log["cmd_samples"], ref.log["cmd_samples"])
    assert r.metrics["position_error"]["mean"] == ref.metrics["position_error"]["mean"]
    assert r.metrics["position_error"]["mean"] < 0.02  # the estimate, not the 5 cm noise


def test_hil_with_one_odometry_per_control_step_gives_the_commands_of_sil_on_the_same_stream(fw) -> None:
    # ODOMETRY on every 10th plant step: the firmware fuses 2 Hz of the 10 Hz navigation, and so does
    # the reference given the same ODOMETRY times (hil_sim --parity passes --odometry-every on)
    scn = scenarios.load("paper-current-nav")
    r = run(scn, HilConfig(firmware=fw, duration=DURATION, odometry_every=10))
    ref10 = run(scn, HilConfig(target="sil", duration=DURATION, odometry_every=10))
    assert r.error is None, r.error
    assert r.link["odometry_sent"] == 51
    assert np.array_equal(r.log["cmd_samples"], ref10.log["cmd_samples"])
    assert r.metrics["position_error"]["mean"] == ref10.metrics["position_error"]["mean"]


def test_a_30_s_host_stall_leaves_the_lockstep_run_valid(fw, ref) -> None:
    scn = scenarios.load("paper-none-nav")
    stalled = []

    def stall(done: int, total: int) -> None:
        if done == 20 and not stalled:
            t0 = time.monotonic()
            time.sleep(30.0)
            stalled.append(time.monotonic() - t0)

    r = run(scn, HilConfig(firmware=fw, duration=DURATION), progress=stall)
    assert stalled and stalled[0] >= 30.0
    assert r.error is None, r.error
    assert np.array_equal(r.log["cmd_samples"], ref.log["cmd_samples"])
