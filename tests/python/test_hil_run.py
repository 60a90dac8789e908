"""hil_sim through the POSIX firmware: a short run that tracks, parity with SIL, ESC telemetry, the current.

One 25 s HIL run of paper-current (500 lockstep steps, about a second of wall
clock) is shared by the tests of this module.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest
from auvmpc import monitor, scenarios
from auvmpc import sil as host_sil
from pymavlink import mavutil

from hil_sim import HilConfig, run
from hil_sim.cli import parity
from hil_sim.firmware import find_posix_firmware

DURATION = 25.0  # s: past metric_start (20 s), so that the parity of mean errors is defined


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())  # `make -s hil-fw`: nothing to do when built


@pytest.fixture(scope="module")
def scn():
    return scenarios.load("paper-current")


@pytest.fixture(scope="module")
def hil(fw, scn, tmp_path_factory):
    tlog = tmp_path_factory.mktemp("hil") / "run.tlog"
    r = run(scn, HilConfig(firmware=fw, duration=DURATION, tlog=str(tlog)))
    assert r.error is None, r.error
    return r, tlog


def test_short_hil_run_tracks(hil) -> None:
    r, _ = hil
    assert r.steps_done == 500
    t = r.log["t"]
    e = np.linalg.norm(r.log["eta"][:, :3] - r.log["eta_d"][:, :3], axis=1)
    assert e[0] > 4.9  # starts at (0, 5, 0), the spiral at (0, 10, 0)
    # the error shrinks window after window, then stays small
    peaks = [e[(t >= a) & (t < a + 5.0)].max() for a in (0.0, 5.0, 10.0, 15.0)]
    assert all(b < a for a, b in itertools.pairwise(peaks)), peaks
    assert e[t >= 20.0].max() < 0.01
    assert r.metrics["position_error"]["mean"] < 0.005
    # the firmware really drove the thrusters: large commands early, all eight used
    assert np.abs(r.log["cmd_samples"]).max() > 2000
    assert (np.abs(r.log["cmd_samples"]).max(axis=0) > 0).all()


def test_lockstep_one_raw_command_per_odometry(hil) -> None:
    r, _ = hil
    link = r.link
    # every ODOMETRY (500 in the loop, one in the set-up) answered by exactly one RawCommand
    assert link["odometry_sent"] == 501
    assert link["can"]["raw_commands"] == 501
    assert link["can"]["raw_command_tid_gaps"] == 0
    fw = link["firmware_link_stats"]
    assert fw is not None
    assert fw["odometry_received"] == 501 and fw["odometry_rejected"] == 0
    assert fw["control_steps"] == 51  # set-up step at 1 us, then t = 0, 0.5, ..., 24.5 s
    # told the current: one AUVMPC_WATER_CURRENT per control step
    assert link["water_current_sent"] == 50


def test_parity_with_sil_thrusters(hil, scn) -> None:
    r, _ = hil
    ref = run(scn, HilConfig(target="sil", duration=DURATION))
    plain = host_sil.run(scn, "dlmpc", precision="float", duration=DURATION, thrusters=0.1)
    p = parity(r, ref, plain.metrics["position_error"]["mean"])
    assert p["samples"] == 50
    # tau within one quantization step sample by sample (measured: the commands are equal)
    assert p["within_one_step"], p
    assert p["cmd_max_abs_diff_counts"] <= 1
    assert p["tau_max_abs_diff_steps"] <= 3.0  # one count on each of a few thrusters at most
    # mean error after 20 s within 1 % of SIL with the thruster option
    assert p["mean_error_rel_diff_sil_thrusters"] < 0.01
    assert p["mean_error_rel_diff"] < 0.01


def test_parity_under_the_random_current_with_its_forecast(fw) -> None:
    """paper-random through the firmware: the preset's forecast of the told current
    (persistence 0 for a draw per sample, running mean) reaches the firmware as
    parameters and gives the host's commands."""
    rnd = scenarios.load("paper-random")
    r = run(rnd, HilConfig(firmware=fw, duration=DURATION))
    assert r.error is None, r.error
    params = r.config["parameters"]
    assert params["MPC_CUR_RHO"] == 0.0 and params["MPC_CUR_WIN"] == 600.0
    assert params["MPC_I_DISC"] == 1.0 and params["MPC_O_PRED"] == 2.0  # the preset: Tustin, RTI
    ref = run(rnd, HilConfig(target="sil", duration=DURATION))
    plain = host_sil.run(rnd, "dlmpc", precision="float", duration=DURATION, thrusters=0.1)
    p = parity(r, ref, plain.metrics["position_error"]["mean"])
    assert p["samples"] == 50
    assert p["within_one_step"], p
    # the same commands, so the same error as the exact replay; plain SIL (not
    # rounded as the firmware sees it) within a few per cent over 20-25 s
    assert p["mean_error_rel_diff"] < 1e-3, p
    assert p["mean_error_rel_diff_sil_thrusters"] < 0.05, p


def test_sil_thruster_option_is_not_plain_sil(scn) -> None:
    """The comparison above means something: without the thruster chain the commands differ."""
    plain = host_sil.run(scn, "dlmpc", precision="float", duration=DURATION)
    with_thr = host_sil.run(scn, "dlmpc", precision="float", duration=DURATION, thrusters=0.1)
    assert "cmd_samples" not in plain.log and "cmd_samples" in with_thr.log
    assert not np.allclose(plain.log["tau"], with_thr.log["tau"])


def test_esc_status_reaches_mavlink_telemetry(hil) -> None:
    r, _ = hil
    link = r.link
    assert link["esc_status_telemetry"] >= 2
    last = link["esc_status_last"]
    assert sorted(last) == [0, 4]
    rpm = last[0]["rpm"] + last[4]["rpm"]
    amps = last[0]["current"] + last[4]["current"]
    volts = last[0]["voltage"] + last[4]["voltage"]
    # what hil_sim's ESCs sent (EscModel: 16 V bus sagging with the current, 0.1 A idle, rpm ~ command)
    assert all(15.0 < v < 16.0 for v in volts)
    assert all(a >= 0.0999 for a in amps)
    assert any(abs(x) > 100 for x in rpm)


def test_tlog_holds_both_directions(hil) -> None:
    _, tlog = hil
    monitor.load_dialect()
    m = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
    counts: dict[str, int] = {}
    while (msg := m.recv_match()) is not None:
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
    assert counts.get("ODOMETRY") == 501  # ours
    assert counts.get("AUVMPC_WATER_CURRENT") == 50
    assert counts.get("AUVMPC_ESC_STATUS", 0) >= 2  # the firmware's
    assert counts.get("PARAM_VALUE", 0) > 50


def test_untold_current_never_reaches_the_firmware(fw, scn, tmp_path: Path) -> None:
    untold = dataclasses.replace(scn, disturbance=dataclasses.replace(scn.disturbance, told=False))
    tlog = tmp_path / "untold.tlog"
    r = run(untold, HilConfig(firmware=fw, duration=DURATION, tlog=str(tlog)))
    assert r.error is None, r.error
    assert r.link["water_current_sent"] == 0
    assert r.config["parameters"]["MPC_USE_CUR"] == 0.0
    assert r.link["mavlink_tx"].get("AUVMPC_WATER_CURRENT", 0) == 0
    # ... so the firmware estimates it, as the host controller does: the same commands
    assert r.config["parameters"]["MPC_CEST_K"] == pytest.approx(0.03)
    ref = run(untold, HilConfig(target="sil", duration=DURATION))
    plain = host_sil.run(untold, "dlmpc", precision="float", duration=DURATION, thrusters=0.1)
    p = parity(r, ref, plain.metrics["position_error"]["mean"])
    assert p["within_one_step"], p
    assert p["mean_error_rel_diff_sil_thrusters"] < 0.01
    est = plain.log["current_used_samples"]
    assert np.abs(est[-1] - [0.15, 0.15, 0.0]).max() < 0.05 < np.abs(est[2] - [0.15, 0.15, 0.0]).max()
    # and reports its estimate in AUVMPC_MPC_STATUS, step by step that of the float SIL run
    # (whose navigation and reference are not rounded as the firmware sees them; the
    # trapezoidal model's 1 - A_ii is below Euler's, so the estimate carries the
    # navigation's rounding a little more: 2.1e-4 seen, hence 5e-4)
    monitor.load_dialect()
    m = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
    seen = {}
    while (msg := m.recv_match(type="AUVMPC_MPC_STATUS")) is not None:
        seen[msg.step] = msg
    steps = sorted(k for k in seen if seen[k].flags & 8)  # trajectory running: the 50 control steps
    assert len(steps) == 50
    for k, step in enumerate(steps):
        msg = seen[step]
        assert msg.flags & 128 and not msg.flags & 32, msg  # CURRENT_ESTIMATED, not CURRENT_KNOWN
        np.testing.assert_allclose([msg.current_n, msg.current_e, msg.current_d], est[k], rtol=0, atol=5e-4)
