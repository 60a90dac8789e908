"""Failed thrusters: the allocation over the remaining set against an independent least-squares
solution, the tau limits, the firmware's detector on esc.Status (detection time, no false alarm),
dead and stuck thrusters in SIL, a fault the vehicle cannot survive (the safe state), the
scenario keys."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from auvmpc import scenarios, sil, vehicles
from auvmpc.thrusters import ESC_HZ, NTHR, Fault, Thrusters

VEHICLES = vehicles.names()


def _thrusts(thr: Thrusters, tau) -> np.ndarray:
    ffi, lib = thr.ffi, thr.lib
    t = ffi.new("auvmpc_real_t[5]", [float(x) for x in tau])
    f = ffi.new("auvmpc_real_t[8]")
    info = ffi.new("auvmpc_alloc_info_t *")
    assert lib.auvmpc_alloc_thrusts(thr._alloc, t, f, info) == 0
    assert info.scale == 1.0, "the test's tau must be inside the envelope"
    return np.array(list(f))


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("failed", range(NTHR))
def test_allocation_on_the_remaining_thrusters_is_the_least_squares_solution(vehicle, failed):
    """One thruster dead: the thrusts are numpy's minimum-norm least-squares solution of
    B[:, rest] f = tau (lstsq), the dead one gets none, and B f = tau."""
    thr = Thrusters("double", 0.0, vehicle=vehicle)
    gain = np.ones(NTHR)
    gain[failed] = 0.0
    if not thr.set_health(gain):
        pytest.skip("this layout cannot lose this thruster (the safe-state test covers it)")
    rest = [i for i in range(NTHR) if i != failed]
    rng = np.random.default_rng(100 + failed)
    lo, hi = thr.tau_limits()
    for _ in range(5):
        tau = rng.uniform(-0.15, 0.15, 5) * np.minimum(-lo, hi)
        got = _thrusts(thr, tau)
        want = np.zeros(NTHR)
        want[rest] = np.linalg.lstsq(thr.B[:, rest], tau, rcond=None)[0]
        assert got[failed] == 0.0
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9)
        assert np.allclose(thr.B @ got, tau, atol=1e-9)


def test_weak_and_stuck_thrusters_in_the_allocation():
    """A weak thruster (gain g) and a stuck one (its thrust fixed) against lstsq of
    B diag(g) f = tau - B fixed."""
    thr = Thrusters("double", 0.0, vehicle="bluerov2-heavy")
    gain = np.ones(NTHR)
    gain[1], gain[6] = 0.5, 0.0
    fixed = np.zeros(NTHR)
    fixed[6] = 12.0
    assert thr.set_health(gain, fixed)
    tau = np.array([15.0, -8.0, 10.0, 0.5, -1.0])
    got = _thrusts(thr, tau)
    bg = thr.B * gain
    want = np.linalg.lstsq(bg, tau - thr.B @ fixed, rcond=None)[0]
    assert np.allclose(got, want, atol=1e-9)
    assert got[6] == 0.0
    assert np.allclose(bg @ got + thr.B @ fixed, tau, atol=1e-9)


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_tau_limits_are_what_the_set_produces_along_each_axis(vehicle):
    """tau_max[j]: the largest s whose allocation of s e_j keeps every thruster in its limits,
    found here by bisection on numpy's pseudo-inverse; shrinks when a thruster fails."""
    thr = Thrusters("double", 0.0, vehicle=vehicle)
    fwd, rev = thr.thrust_fwd_max, thr.thrust_rev_max

    def inside(bp, s, j):
        f = bp[:, j] * s
        return np.all(f <= fwd * (1 + 1e-12)) and np.all(f >= -rev * (1 + 1e-12))

    healthy_hi = thr.tau_limits()[1]
    for gain_failed in (None, 0):
        if gain_failed is not None:
            g = np.ones(NTHR)
            g[gain_failed] = 0.0
            assert thr.set_health(g)
        bp = np.linalg.pinv(thr.B * (np.ones(NTHR) if gain_failed is None else g))
        hi = thr.tau_limits()[1]
        for j in range(5):
            a, b = 0.0, 1e4
            for _ in range(200):
                m = 0.5 * (a + b)
                a, b = (m, b) if inside(bp, m, j) else (a, m)
            assert hi[j] == pytest.approx(a, rel=1e-9)
        if gain_failed is not None:
            assert np.all(hi <= healthy_hi + 1e-9) and np.any(hi < healthy_hi - 1e-6)


def test_a_fault_the_set_cannot_survive_ends_in_the_safe_state():
    """The paper's layout with three of its four vertical thrusters lost cannot make heave and pitch:
    the allocation refuses, the chain goes to the safe state (every command zero)."""
    thr = Thrusters("double", 0.0, vehicle="paper")
    g = np.ones(NTHR)
    g[4:7] = 0.0
    assert not thr.set_health(g)
    assert thr.safe_state
    assert np.all(thr.command([50.0, 0.0, 20.0, 0.0, 0.0]) == 0)


# ------------------------------------------------------------------ detection from esc.Status


def _drive(thr: Thrusters, seconds: float, dt: float = 0.05, seed: int = 3, ts: float = 0.1, amp: float = 0.4):
    """The firmware side commands a varying tau every ts, the vehicle side steps: returns the
    command log."""
    rng = np.random.default_rng(seed)
    cmds = []
    lo, hi = thr.tau_limits()
    tau = np.zeros(5)
    cmd = np.zeros(NTHR, dtype=np.int16)
    for i in range(round(seconds / dt)):
        if i % round(ts / dt) == 0:
            if i % round(1.0 / dt) == 0:
                tau = rng.uniform(-amp, amp, 5) * np.minimum(-lo, hi)
            cmd = thr.command(tau)
            cmds.append(cmd.copy())
        thr.step(cmd, dt)
    return np.array(cmds)


DETECT_S = (3 + 1) / ESC_HZ  # (n_confirm + 1) status periods (thruster_health.h)


@pytest.mark.parametrize("kind,value,state", [("dead", 0.0, "dead"), ("stuck", 0.5, "stuck"), ("weak", 0.4, "weak")])
def test_detection_from_esc_status_within_the_stated_time(kind, value, state):
    thr = Thrusters("double", 0.1, vehicle="bluerov2-heavy", faults=[Fault(3, 4.0, kind, value)])
    cmds = _drive(thr, 12.0, amp=0.8 if kind in ("weak", "stuck") else 0.4)
    assert thr.events and thr.events[-1]["state"] == state, thr.events
    ev = thr.events[-1]
    assert all(e["thruster"] == 3 for e in thr.events)
    # from the time the rotor departs from its command by more than the tolerance (a dead or weak
    # one at the fault; a stuck one once the command leaves the stuck value) to the firmware's view
    t_cmd = np.arange(len(cmds)) * 0.1
    start = 4.0
    if kind == "stuck":
        # the envelope of the last HIST (8) commands must leave the stuck command by the tolerance
        off = np.abs(cmds[:, 2] - value * 8191) > 0.25 * 8191
        away = np.array([k >= 7 and t_cmd[k] >= 4.0 and off[k - 7:k + 1].all() for k in range(len(cmds))])
        start = max(4.0, float(t_cmd[away][0]))
    if kind == "weak":
        asks = (t_cmd >= 4.0) & (((np.abs(cmds[:, 2]) - 512) / (8191 - 512)) ** 2 > 0.16)
        start = max(4.0, float(t_cmd[asks][0]))
    assert 4.0 < ev["t"] <= start + DETECT_S + 0.2 + 1e-9, (ev, start)
    after = cmds[round((ev["t"] + 0.1) / 0.1):]
    if state in ("dead", "stuck"):
        assert np.all(after[:, 2] == 0), "a failed thruster gets no command"
    else:
        assert ev["gain"] == pytest.approx(value, abs=0.1)


def test_no_false_alarm_and_the_same_commands_when_healthy():
    """With every thruster healthy the detector stays quiet over varying commands, and the
    commands are those of a chain without it."""
    with_det = Thrusters("double", 0.1, vehicle="bluerov2-heavy", detect=True)
    without = Thrusters("double", 0.1, vehicle="bluerov2-heavy", detect=False)
    a, b = _drive(with_det, 20.0), _drive(without, 20.0)
    assert with_det.events == []
    assert np.array_equal(a, b)
    assert np.abs(a).max() > 2000


def test_silent_esc_and_operator_word():
    from auvmpc.thrusters import _app_module

    app = _app_module()
    ffi, lib = app.ffi, app.lib
    h = ffi.new("auvmpc_thr_health_t *")
    lib.auvmpc_thr_health_init(h, ffi.NULL)
    cmd = ffi.new("int16_t[8]", [1000] * 8)
    lib.auvmpc_thr_health_command(h, cmd, 0)
    assert not lib.auvmpc_thr_health_poll(h, 100_000_000)  # off by default
    cfg = ffi.new("auvmpc_thr_health_cfg_t *")
    lib.auvmpc_thr_health_cfg_default(cfg)
    cfg.silent_us = 1_000_000
    lib.auvmpc_thr_health_init(h, cfg)
    cmd = ffi.new("int16_t[8]", [1000] * 8)
    lib.auvmpc_thr_health_command(h, cmd, 0)
    for k in range(1, 6):  # every ESC reports for 1 s, then ESC 5 goes quiet
        for i in range(8):
            if i != 4 or k < 3:
                assert not lib.auvmpc_thr_health_status(h, i, 0, int(3500 * 1000 / 8191), 0.3, k * 200000)
        lib.auvmpc_thr_health_command(h, cmd, k * 200000)
    assert not lib.auvmpc_thr_health_poll(h, 1_300_000)       # 0.9 s since its last report: not yet
    assert lib.auvmpc_thr_health_poll(h, 1_500_000)           # 1.1 s: silent
    assert h.state[4] == lib.AUVMPC_THR_SILENT and h.gain[4] == 0.0
    assert lib.auvmpc_thr_health_operator(h, 1, True) and h.state[1] == lib.AUVMPC_THR_OPERATOR
    assert lib.auvmpc_thr_health_failed(h) == 2
    assert lib.auvmpc_thr_health_operator(h, 4, False) and h.state[4] == lib.AUVMPC_THR_OK
    assert not lib.auvmpc_thr_health_operator(h, 9, True)


# ------------------------------------------------------------------ SIL runs


@pytest.mark.parametrize("kind,value", [("dead", 0.0), ("stuck", -0.6)])  # stuck away from its command
def test_dead_and_stuck_thruster_in_sil(kind, value):
    """BlueROV2 Heavy survey, thruster 1 (a horizontal one) failing at 40 s: detected within the
    stated time, no runaway, mean error after the fault <= 0.1 m and the worst <= 0.5 m."""
    scn = copy.deepcopy(scenarios.load("bluerov2-survey"))
    scn.faults = [Fault(1, 40.0, kind, value)]
    # the preset's 6-DOF plant: the allocation's roll row holds roll (docs/vehicles.md)
    r = sil.run(scn, "dlmpc", duration=80.0)
    det = r.config["thrusters"]["detected"]
    assert det and all(e["thruster"] == 1 for e in det) and det[-1]["state"] == kind, det
    assert 40.0 < det[0]["t"] <= 40.0 + DETECT_S + 0.1
    assert r.config["metric_start"] == 40.0
    pe = r.metrics["position_error"]
    assert pe["mean"] <= 0.1 and pe["max"] <= 0.5, pe
    cmd = r.log["cmd_samples"]
    t = r.log["t_samples"]
    assert np.all(cmd[t > det[-1]["t"] + 0.1][:, 0] == 0)
    assert np.any(cmd[t < 40.0][:, 0] != 0)


def test_fault_keys_in_a_scenario_are_checked():
    base = {"duration": 30.0, "trajectory": {"type": "spiral"}, "vehicle": "bluerov2-heavy"}
    ok = scenarios.from_dict({**base, "fault": [{"thruster": 2, "at": 5.0, "kind": "weak", "value": 0.5}]})
    assert ok.faults == [Fault(2, 5.0, "weak", 0.5)] and ok.vehicle == "bluerov2-heavy"
    bad = [
        ({"vehicle": "orca"}, "key 'vehicle' = 'orca': expected one of paper, bluerov2-heavy"),
        ({"fault": [{"thruster": 0, "at": 1.0, "kind": "dead"}]}, "fault[0].thruster' = 0: expected an integer 1..8"),
        ({"fault": [{"thruster": 1, "at": 1.0, "kind": "stuck"}]}, "fault[0].value' is missing"),
        ({"fault": [{"thruster": 1, "at": 1.0, "kind": "stuck", "value": 1.5}]}, "the stuck command in -1..1"),
        ({"fault": [{"thruster": 1, "at": -1.0, "kind": "dead"}]}, "fault[0].at' = -1.0: expected a time >= 0 s"),
        ({"fault": [{"thruster": 1, "at": 1.0, "kind": "burnt"}]}, "expected one of dead, stuck, weak"),
    ]
    for extra, msg in bad:
        with pytest.raises(scenarios.ScenarioError, match=msg.replace("[", r"\[").replace("]", r"\]")
                           .replace(".", r"\.")):
            scenarios.from_dict({**base, **extra}, "f.toml")


# ------------------------------------------------------------------ HIL


def test_dead_thruster_in_hil_gives_the_commands_of_sil(tmp_path):
    """paper-current, vertical thruster 5 dead at 10 s, through the POSIX firmware (its detector fed by
    hil_sim's ESCs over DroneCAN at 5 Hz) and through hil_sim's SIL target (the same C detector in
    process, fed the same reports, which re-allocates the held tau as the firmware's next RawCommand
    does): the commands are equal up to the fault, both stop thruster 5 within a control step of each
    other (as the ESC reports and the ODOMETRY interleave; measured: mostly the same step) and shrink
    the MPC's bounds, and afterwards the thrusts stay within 5 % of full thrust (median 0.5 %)."""
    from hil_sim import HilConfig, run
    from hil_sim.firmware import find_posix_firmware

    scn = copy.deepcopy(scenarios.load("paper-current"))
    scn.faults = [Fault(5, 10.0, "dead")]
    tlog = tmp_path / "fault.tlog"
    h = run(scn, HilConfig(firmware=str(find_posix_firmware()), duration=25.0, esc_status_hz=ESC_HZ,
                           tlog=str(tlog)))
    assert h.error is None, h.error
    ref = run(scn, HilConfig(target="sil", duration=25.0))
    a, b = h.log["cmd_samples"].astype(int), ref.log["cmd_samples"].astype(int)
    t = h.log["t_samples"]
    before = t < 10.0
    assert np.abs(a[before] - b[before]).max() <= 1
    assert np.any(a[before][:, 4] != 0)
    stop_a, stop_b = np.argmax((a[:, 4] == 0) & ~before), np.argmax((b[:, 4] == 0) & ~before)
    # the ESC reports and the ODOMETRY travel on two links: a report may reach the firmware before or
    # after the step it was sent with (hil_sim sends it while the firmware computes), so the change can
    # take effect one RawCommand apart, and then the bounds one control step apart
    assert abs(int(stop_a) - int(stop_b)) <= 1 and t[stop_a] <= 10.0 + DETECT_S + 0.5
    assert np.all(a[stop_a:, 4] == 0) and np.all(b[stop_b:, 4] == 0)
    # in thrust (a command near zero may sit either side of the deadband: +-300 counts, 0.1 N)
    thr = Thrusters("float", 0.0)
    fa = np.array([thr.thrust_of(c) for c in a])
    fb = np.array([thr.thrust_of(c) for c in b])
    assert np.abs(fa - fb).max() <= 0.05 * thr.thrust_fwd_max, np.abs(fa - fb).max()
    assert np.median(np.abs(fa - fb)[stop_a:]) <= 0.005 * thr.thrust_fwd_max
    assert h.metrics["position_error"]["max"] < 0.5
    # and the firmware says so: STATUSTEXT, AUVMPC_MPC_STATUS.thrusters_failed, SYS_STATUS health
    from auvmpc import monitor
    from pymavlink import mavutil

    monitor.load_dialect()
    m = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
    texts, failed = [], set()
    motor_health: dict[bool, list[bool]] = {False: [], True: []}  # SYS_STATUS before / after the report
    seen_failed = False
    while (msg := m.recv_match()) is not None:
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.get_type() == "AUVMPC_MPC_STATUS":
            failed.add(msg.thrusters_failed)
            seen_failed = seen_failed or msg.thrusters_failed != 0
        elif msg.get_type() == "SYS_STATUS":
            ok = bool(msg.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
            motor_health[seen_failed].append(ok)
    assert any("thrusters: 1 failed, reallocated over the rest" in t for t in texts), texts
    assert failed == {0, 1 << 4}
    # SYS_STATUS goes at 1 Hz of wall clock: a lockstep run may see none after the fault
    assert all(motor_health[False]) and not any(motor_health[True]), motor_health


def test_bluerov2_dead_thruster_in_hil_gives_the_commands_of_sil():
    """bluerov2-station on its 6-DOF plant, vertical thruster 6 dead at 25 s, through the POSIX
    float firmware (VEHICLE stored and the firmware restarted on it; roll and roll rate in ODOMETRY)
    and through hil_sim's SIL target in float, which is given what the firmware decodes: pitch and yaw
    from the quaternion that carries the roll too, and the roll row's roll from that quaternion
    (hil_sim.fwview.roll_seen). The commands are equal bit for bit up to the fault (the roll row's
    too: they are not those of the five rows alone; a reference that decoded the quaternion without
    the roll and latched the plant's double roll was up to 1 157 counts apart: a thrust near zero
    either side of the deadband), both stop thruster 6 within a control step of each other (the ESC
    reports and the ODOMETRY interleave), the thrusts after it stay within 5 % of full thrust (median
    0.5 %), and the errors after 20 s stay within the targets."""
    from hil_sim import HilConfig, run
    from hil_sim.firmware import find_posix_firmware

    scn = copy.deepcopy(scenarios.load("bluerov2-station"))
    assert scn.plant_dof is None and vehicles.preset(scn.vehicle).six_dof
    scn.faults = [Fault(6, 25.0, "dead")]
    h = run(scn, HilConfig(firmware=str(find_posix_firmware(precision="float")), precision="float",
                           duration=35.0, esc_status_hz=ESC_HZ))
    assert h.error is None, h.error
    ref = run(scn, HilConfig(target="sil", precision="float", duration=35.0))
    assert ref.error is None, ref.error
    a, b = h.log["cmd_samples"].astype(int), ref.log["cmd_samples"].astype(int)
    n = min(len(a), len(b))  # the float32 ts's last sample may fall either side of the end
    assert n >= 340
    a, b = a[:n], b[:n]
    t = h.log["t_samples"][:n]
    assert np.abs(t - ref.log["t_samples"][:n]).max() < 1e-5
    before = t < 25.0
    assert np.array_equal(a[before], b[before]), np.abs(a[before] - b[before]).max()
    assert np.any(a[before][:, 5] != 0)
    # the roll row is in the firmware's commands: a chain without it commands otherwise
    plain = Thrusters("double", 0.0, vehicle=scn.vehicle, roll_row=False)
    taus = ref.log["tau_samples"][:n][before]
    plain_cmd = np.array([plain.command(x) for x in taus])
    assert np.abs(plain_cmd - a[before]).max() > 50
    stop_a, stop_b = np.argmax((a[:, 5] == 0) & ~before), np.argmax((b[:, 5] == 0) & ~before)
    assert abs(int(stop_a) - int(stop_b)) <= 1 and t[stop_a] <= 25.0 + DETECT_S + 0.5
    assert np.all(a[stop_a:, 5] == 0) and np.all(b[stop_b:, 5] == 0)
    # after the fault the detections may be a step apart, and the loops part: compared in thrust (T200
    # curve; measured: at most 0.29 N, 22 quantization steps, median 0.13 steps, of 51 N full thrust)
    fa = np.array([plain.thrust_of(c) for c in a])
    fb = np.array([plain.thrust_of(c) for c in b])
    after = slice(max(int(stop_a), int(stop_b)), n)
    assert np.abs(fa[after] - fb[after]).max() <= 0.05 * plain.thrust_fwd_max
    assert np.median(np.abs(fa[after] - fb[after])) <= 0.005 * plain.thrust_fwd_max
    for r in (h, ref):
        pe = r.metrics["position_error"]
        assert pe["mean"] <= 0.1 and pe["max"] <= 0.5, pe


def test_the_failure_campaign_flies_the_six_dof_plant_with_enough_runs():
    """The shipped spec: no plant.dof pin (the preset's 6-DOF plant) and enough runs per controller
    for a Wilson lower bound of the success rate at 99 % (n / (n + 1.96^2) >= 0.99 without a
    failure: n >= 381)."""
    from pathlib import Path

    from auvmpc import campaign

    spec_path = Path(__file__).resolve().parents[2] / "campaigns" / "bluerov2-thruster-failure.toml"
    spec = campaign.load_spec(spec_path)
    runs = campaign.expand(spec)
    per = {}
    for r in runs:
        assert r.scenario.get("plant", {}).get("dof") is None, r.scenario.get("plant")
        assert r.scenario["vehicle"] == "bluerov2-heavy" and r.thrusters == 0.1
        per[r.controller] = per.get(r.controller, 0) + 1
    assert set(per) == {"dlmpc", "mpc", "tsmc"}
    for n in per.values():
        assert n / (n + 1.96**2) >= 0.99, per
