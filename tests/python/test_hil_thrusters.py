"""The thruster chain of SIL and HIL (auvmpc.thrusters), the SIL thruster option, and the
reference's replay of what the firmware sees (hil_sim.runner.navigation_seen, the C spiral the firmware's way)
checked bit for bit against the firmware's own telemetry."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from auvmpc import scenarios
from auvmpc import sil as host_sil
from auvmpc.thrusters import CMD_MAX, NTHR, Thrusters
from auvmpc.trajectories import Spiral

from hil_sim import HilConfig
from hil_sim.firmware import REPO, find_posix_firmware
from hil_sim.runner import _Link, navigation_seen


@pytest.fixture(scope="module")
def thr() -> Thrusters:
    return Thrusters("float", 0.1)


def test_tau_inside_the_envelope_comes_back_within_quantization(thr) -> None:
    tau = np.array([60.0, -30.0, 20.0, 5.0, -8.0])
    cmd = thr.command(tau)
    assert cmd.dtype == np.int16 and cmd.shape == (NTHR,)
    assert thr.last_info["scale"] == 1.0 and not thr.last_info["saturated"]
    back = thr.tau_of(thr.thrust_of(cmd))
    # each thrust is off by at most half a count's thrust; B has entries of magnitude <= ~1 m
    assert np.abs(back - tau).max() < 8 * thr.quantization_step()
    assert np.allclose(back, thr.last_info["tau_commanded"], atol=1e-4)


def test_tau_outside_the_envelope_keeps_its_direction(thr) -> None:
    tau = np.array([2000.0, 1000.0, 0.0, 0.0, 100.0])
    cmd = thr.command(tau)
    info = thr.last_info
    assert info["saturated"] and 0.0 < info["scale"] < 1.0
    assert np.abs(cmd).max() == CMD_MAX or np.abs(cmd).max() >= CMD_MAX - 1
    back = np.asarray(info["tau_commanded"])
    cos = back @ tau / (np.linalg.norm(back) * np.linalg.norm(tau))
    assert cos > 0.9999


def test_rotor_lag_is_the_exact_first_order_step() -> None:
    t = Thrusters("double", 0.2)
    cmd = np.array([4000, -4000, 1000, 0, 8191, -8192, 300, 301])
    tau1 = t.step(cmd, 0.05)
    a = math.exp(-0.05 / 0.2)
    assert np.allclose(t.state, cmd * (1 - a), rtol=0, atol=1e-9)
    assert np.allclose(tau1, t.tau_of(t.thrust_of(cmd * (1 - a))))
    t.step(cmd, 0.05)
    assert np.allclose(t.state, cmd * (1 - a * a), rtol=0, atol=1e-9)
    no_lag = Thrusters("double", 0.0)
    assert np.array_equal(no_lag.step(cmd, 0.05), no_lag.tau_of(no_lag.thrust_of(cmd)))
    assert no_lag.thrust_of([300])[0] == 0.0  # the deadband


@pytest.mark.parametrize("call, words", [
    (lambda t: t.command([1.0, 2.0, math.nan, 0.0, 0.0]), "tau: expected 5 finite numbers"),
    (lambda t: t.command([1.0, 2.0]), "tau: expected 5 finite numbers"),
    (lambda t: t.step([9000] * 8, 0.05), "expected 8 values in [-8192, 8191]"),
    (lambda t: t.step([0] * 8, 0.0), "dt: expected > 0"),
    (lambda t: Thrusters("float", -1.0), "time_constant: expected a number >= 0"),
])
def test_bad_input_is_named(thr, call, words) -> None:
    with pytest.raises(ValueError, match=None) as exc:
        call(thr)
    assert words in str(exc.value)


def test_sil_thruster_option_puts_the_chain_between_controller_and_plant() -> None:
    scn = scenarios.load("paper-current")
    r = host_sil.run(scn, "dlmpc", precision="float", duration=21.0, thrusters=0.0)
    log = r.log
    sub = 10
    # without lag the plant gets exactly what the quantized commands make, held over the sample
    for k in (0, 5, 40):
        for j in range(sub):
            assert np.array_equal(log["cmd"][k * sub + j], log["cmd_samples"][k])
            assert np.allclose(log["tau"][k * sub + j], log["tau_cmd_samples"][k], rtol=0, atol=1e-4)
    # and that is the controller's tau up to the quantization
    assert np.abs(log["tau_cmd_samples"] - log["tau_samples"]).max() < 1.0
    lagged = host_sil.run(scn, "dlmpc", precision="float", duration=21.0, thrusters=0.3)
    # with lag the first step after a change of command is short of it
    assert not np.allclose(lagged.log["tau"][1], lagged.log["tau_cmd_samples"][0], atol=1.0)
    assert r.config["thrusters"]["time_constant"] == 0.0


def test_sil_cli_thrusters_flag() -> None:
    run = [sys.executable, "-m", "auvmpc", "sil", "--scenario", "paper-current", "--controller", "dlmpc",
           "--duration", "21"]
    r = subprocess.run([*run, "--thrusters", "0.2"], cwd=REPO, capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 0, r.stderr
    assert "thrusters T = 0.2 s" in r.stdout
    r = subprocess.run([*run, "--thrusters", "-1"], cwd=REPO, capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 2
    assert "--thrusters: expected a number of seconds >= 0" in r.stderr and "Traceback" not in r.stderr


def test_reference_sees_what_the_firmware_sees() -> None:
    """navigation_seen and the C spiral (scheme rotated, float) against ATTITUDE, LOCAL_POSITION_NED and
    POSITION_TARGET_LOCAL_NED of the float firmware: the same bits."""
    link = _Link(HilConfig(firmware=str(find_posix_firmware())))
    rng = np.random.default_rng(5)
    spiral = Spiral(scheme="rotated", precision="float")
    f32 = np.float32
    try:
        def check(t_us: int, eta: np.ndarray, nu: np.ndarray, traj_t_us: int | None) -> None:
            link.odometry(t_us, eta, nu)
            link.can.wait_raw_command(2.0, None, link.alive)
            # Telemetry sent before this ODOMETRY was processed is stale: an ACTUATOR_OUTPUT_STATUS
            # stamped with its time can only come after it, and so does all that follows it on the
            # stream (an event, not a sleep).
            link.mav.wait(lambda m: m.get_type() == "ACTUATOR_OUTPUT_STATUS" and m.time_usec == t_us, 10.0,
                          "ACTUATOR_OUTPUT_STATUS of this ODOMETRY", link.alive)
            e, n, _ = navigation_seen(eta, nu, None)
            want = {"ATTITUDE", "LOCAL_POSITION_NED"} | ({"POSITION_TARGET_LOCAL_NED"} if traj_t_us else set())
            got = {}
            while want - set(got):
                m = link.mav.wait(lambda m: m.get_type() in want, 10.0, "telemetry", link.alive)
                got[m.get_type()] = m
            att, pos = got["ATTITUDE"], got["LOCAL_POSITION_NED"]
            assert (att.pitch, att.yaw) == (f32(e[3]), f32(e[4])), (att, e)
            assert (att.pitchspeed, att.yawspeed) == (f32(n[3]), f32(n[4]))
            assert (pos.x, pos.y, pos.z) == tuple(f32(v) for v in e[:3])
            if traj_t_us:
                ref = spiral.firmware_now(float(f32(traj_t_us) * f32(1e-6)))
                tgt = got["POSITION_TARGET_LOCAL_NED"]
                assert (tgt.x, tgt.y, tgt.z) == (ref[0], ref[1], ref[2]), (tgt, ref)

        eta0 = np.array([0.0, 5.0, 0.0, 0.0, 0.0])
        check(1, eta0, np.zeros(5), None)
        assert link.mav.command(400, 1.0, alive=link.alive) == 0
        assert link.mav.command(300, alive=link.alive) == 0  # spiral from t0 = 1 us
        for t_us in (600_000, 37_000_000, 123_456_789):  # control steps (after a gap: re-anchored)
            eta = np.concatenate([rng.normal(0.0, 7.0, 3), [rng.uniform(-0.4, 0.4), rng.uniform(-9.0, 9.0)]])
            nu = rng.normal(0.0, 0.5, 5)
            check(t_us, eta, nu, t_us - 1)
    finally:
        link.close()


def test_reference_sees_the_roll_the_firmware_sees() -> None:
    """A 6-DOF plant's ODOMETRY carries the roll in its quaternion and the roll rate: navigation_seen
    (given the roll) decodes pitch and yaw from that quaternion and roll_seen the roll row's (roll,
    roll rate), equal to the float firmware's ATTITUDE bit for bit. Decoding the quaternion without
    the roll gives other pitch and yaw bits (the reference was up to 1 157 RawCommand counts from the
    BlueROV2 Heavy's float firmware that way, docs/hil.md)."""
    from hil_sim.fwview import roll_seen

    link = _Link(HilConfig(firmware=str(find_posix_firmware())))
    rng = np.random.default_rng(11)
    f32 = np.float32
    differs = 0
    try:
        for k in range(6):
            t_us = 1 + 50_000 * k
            eta = np.concatenate([rng.normal(0.0, 7.0, 3), [rng.uniform(-0.4, 0.4), rng.uniform(-3.0, 3.0)]])
            nu = rng.normal(0.0, 0.5, 5)
            roll = (float(rng.uniform(-0.3, 0.3)), float(rng.normal(0.0, 0.2)))
            link.odometry(t_us, eta, nu, roll)
            link.can.wait_raw_command(2.0, None, link.alive)
            link.mav.wait(lambda m, t=t_us: m.get_type() == "ACTUATOR_OUTPUT_STATUS" and m.time_usec == t, 10.0,
                          "ACTUATOR_OUTPUT_STATUS of this ODOMETRY", link.alive)
            att = link.mav.wait(lambda m: m.get_type() == "ATTITUDE", 10.0, "ATTITUDE", link.alive)
            e, _, _ = navigation_seen(eta, nu, None, roll)
            phi, p = roll_seen(eta, roll)
            assert (att.pitch, att.yaw) == (f32(e[3]), f32(e[4])), (att, e)
            assert (att.roll, att.rollspeed) == (f32(phi), f32(p)), (att, phi, p)
            e0, _, _ = navigation_seen(eta, nu, None)
            differs += int((f32(e0[3]), f32(e0[4])) != (f32(e[3]), f32(e[4])))
    finally:
        link.close()
    assert differs >= 1, differs


def test_parity_judges_thrust_through_the_runs_vehicle() -> None:
    """hil_sim --parity's thrust and tau use the run's vehicle's curve (here the BlueROV2 Heavy's T200,
    not the paper's): a thruster near zero either side of the deadband is more than a thousand counts
    apart but less than one quantization step in thrust (the 1 157 counts of docs/hil.md)."""
    from types import SimpleNamespace

    from hil_sim.cli import parity

    bl = Thrusters("double", 0.0, vehicle="bluerov2-heavy")
    q = bl.quantization_step()
    a = np.array([[589, -3719, 3360, -845, 2211, 998, -2139, -2970]], dtype=np.int16)
    b = np.array([[-568, -3718, 3359, -833, 2210, 998, -2139, -2970]], dtype=np.int16)

    def result(cmd: np.ndarray) -> SimpleNamespace:
        tau = bl.tau_of(bl.thrust_of(cmd[0]))[None, :]
        return SimpleNamespace(log={"cmd_samples": cmd, "tau_samples": tau}, metrics=None,
                               config={"thrusters": {"quantization_step_N": q, "vehicle": "bluerov2-heavy"}})

    p = parity(result(a), result(b))
    df = np.abs(bl.thrust_of(a[0]) - bl.thrust_of(b[0]))
    assert p["cmd_max_abs_diff_counts"] == 1157
    assert p["thrust_max_abs_diff_N"] == pytest.approx(df.max(), rel=1e-12)
    assert df[0] < q  # the deadband jump: a fraction of a step
    paper = Thrusters("double", 0.0)
    assert abs(np.abs(paper.thrust_of(a[0]) - paper.thrust_of(b[0])).max() - df.max()) > 1e-3  # the curve matters
