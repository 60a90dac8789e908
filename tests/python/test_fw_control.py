"""Commands, the control scheduler on the ODOMETRY clock, and the navigation failsafe."""

from __future__ import annotations

import math
import time
from typing import Any

from fw_harness import (
    collect,
    command,
    link_stats,
    mavlink,
    send_odometry,
    wait_msg,
)

ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
START = mavlink.MAV_CMD_MISSION_START
PAUSE = mavlink.MAV_CMD_DO_PAUSE_CONTINUE
ACCEPTED = mavlink.MAV_RESULT_ACCEPTED


def tau_of(conn: Any, cond=None, timeout: float = 20.0) -> list[float]:
    act = wait_msg(conn, "ACTUATOR_OUTPUT_STATUS", timeout=timeout, cond=cond)
    assert act is not None
    assert act.active == 0x1F
    return list(act.actuator[:5])


def test_arm_and_start_refused_without_navigation(conn: Any) -> None:
    assert command(conn, ARM, 1).result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(conn, START).result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert command(conn, PAUSE, 0).result == mavlink.MAV_RESULT_DENIED
    assert command(conn, ARM, 7).result == mavlink.MAV_RESULT_DENIED


def test_disarmed_odometry_gives_zero_thrust(conn: Any) -> None:
    for k in range(4):
        send_odometry(conn, k * 500_000)
    assert tau_of(conn, cond=lambda m: m.time_usec == 1_500_000) == [0.0] * 5
    mpc = wait_msg(conn, "AUVMPC_MPC_STATUS", cond=lambda m: m.time_usec == 1_500_000)
    assert mpc.flags & mavlink.AUVMPC_MPC_FLAGS_ARMED == 0


def test_arm_start_odometry_runs_steps_with_finite_tau(conn: Any) -> None:
    send_odometry(conn, 0)
    assert command(conn, ARM, 1).result == ACCEPTED
    hb = wait_msg(conn, "HEARTBEAT")
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == mavlink.MAV_STATE_ACTIVE
    assert command(conn, START).result == ACCEPTED
    steps0 = link_stats(conn).control_steps
    for k in range(1, 7):  # one ODOMETRY per Ts = 0.5 s
        send_odometry(conn, k * 500_000)
    mpc = wait_msg(conn, "AUVMPC_MPC_STATUS", cond=lambda m: m.time_usec == 3_000_000)
    assert mpc is not None
    assert mpc.outer_status in (0, 1) and mpc.inner_status in (0, 1)  # optimal or iteration limit
    assert mpc.flags & mavlink.AUVMPC_MPC_FLAGS_ARMED and mpc.flags & mavlink.AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING
    assert mpc.outer_iterations >= 0 and math.isfinite(mpc.outer_cost) and math.isfinite(mpc.inner_cost)
    # The spiral starts at (0, 10): from (0, 5) the vehicle must be pushed east.
    assert mpc.tracking_error > 4.0
    tau = tau_of(conn, cond=lambda m: m.time_usec == 3_000_000)
    assert all(math.isfinite(v) for v in tau) and any(abs(v) > 1.0 for v in tau)
    assert all(abs(v) <= 200.0 + 1e-3 for v in tau[:3]) and all(abs(v) <= 50.0 + 1e-3 for v in tau[3:])
    assert tau[1] > 0.0
    stats = link_stats(conn, cond=lambda s: s.control_steps >= steps0 + 6)
    assert stats.control_steps == steps0 + 6
    # Lockstep: ODOMETRY every 0.1 s of navigation time steps only when Ts has elapsed.
    for k in range(10):
        send_odometry(conn, 5_000_000 + k * 100_000)
    stats = link_stats(conn, cond=lambda s: s.odometry_received >= stats.odometry_received + 10)
    assert stats.control_steps == steps0 + 6 + 2
    tgt = wait_msg(conn, "POSITION_TARGET_LOCAL_NED")
    # The paper's spiral at t = 5.5 s (the last step): x = 10 sin(0.03 t), y = 10 cos(0.03 t), z = -0.05 t.
    t = 5.5
    assert abs(tgt.x - 10 * math.sin(0.03 * t)) < 1e-3 and abs(tgt.y - 10 * math.cos(0.03 * t)) < 1e-3
    assert abs(tgt.z + 0.05 * t) < 1e-4
    # Pause holds the reference, continue resumes it, disarm zeroes thrust.
    assert command(conn, PAUSE, 0).result == ACCEPTED
    assert command(conn, PAUSE, 1).result == ACCEPTED
    assert command(conn, ARM, 0).result == ACCEPTED
    send_odometry(conn, 6_000_000)
    assert tau_of(conn, cond=lambda m: m.time_usec == 6_000_000) == [0.0] * 5
    hb = wait_msg(conn, "HEARTBEAT")
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == mavlink.MAV_STATE_STANDBY


def test_failsafe_on_lost_navigation_and_recovery(conn: Any) -> None:
    conn.mav.param_set_send(1, 1, b"FS_NAV_TMO", 0.3, mavlink.MAV_PARAM_TYPE_REAL32)
    assert abs(wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "FS_NAV_TMO").param_value - 0.3) < 1e-6
    send_odometry(conn, 0)
    assert command(conn, ARM, 1).result == ACCEPTED
    assert command(conn, START).result == ACCEPTED
    send_odometry(conn, 500_000)
    assert any(abs(v) > 0 for v in tau_of(conn, cond=lambda m: m.time_usec == 500_000))
    # Navigation stops: after 0.3 s of wall clock, failsafe.
    got = collect(conn, ["STATUSTEXT", "HEARTBEAT"], timeout=20.0,
                  until=lambda ms: any(m.get_type() == "HEARTBEAT" and m.system_status == mavlink.MAV_STATE_CRITICAL
                                       for m in ms))
    assert any(m.get_type() == "STATUSTEXT" and "failsafe" in m.text for m in got)
    assert got[-1].system_status == mavlink.MAV_STATE_CRITICAL
    assert tau_of(conn) == [0.0] * 5
    mpc = wait_msg(conn, "AUVMPC_MPC_STATUS")
    assert mpc.flags & mavlink.AUVMPC_MPC_FLAGS_FAILSAFE
    # While in failsafe an arm request is refused; the vehicle stays armed.
    assert command(conn, ARM, 1).result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    # Navigation returns: recovery, control resumes.
    send_odometry(conn, 1_000_000)
    text = wait_msg(conn, "STATUSTEXT", cond=lambda m: "recovered" in m.text)
    assert text is not None
    send_odometry(conn, 1_500_000)
    tau = tau_of(conn, cond=lambda m: m.time_usec == 1_500_000)
    assert all(math.isfinite(v) for v in tau) and any(abs(v) > 0 for v in tau)
    # With navigation flowing (faster than FS_NAV_TMO), the heartbeat is ACTIVE again
    # (a heartbeat queued before the recovery, or sent after a stall of this
    # process under load, may still say CRITICAL: the next ones must not).
    # The heartbeat is 1 Hz of the firmware's clock: under QEMU on a loaded host that
    # can be many seconds of wall clock, so the wait is a generous deadline (60 s of
    # wall clock, ODOMETRY every 0.1-0.2 s), not a count of tries.
    seen = []
    deadline = time.monotonic() + 60.0
    k = 0
    while time.monotonic() < deadline:
        send_odometry(conn, 2_000_000 + k * 100_000)
        k += 1
        hb = wait_msg(conn, "HEARTBEAT", timeout=0.1)
        if hb is not None:
            seen.append(hb)
            if hb.system_status == mavlink.MAV_STATE_ACTIVE:
                break
    assert seen, "no HEARTBEAT while navigation flows"
    hb = seen[-1]
    assert hb.system_status == mavlink.MAV_STATE_ACTIVE, [m.system_status for m in seen]
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def test_navigation_clock_going_back_restarts_the_schedule(conn: Any) -> None:
    send_odometry(conn, 10_000_000)
    send_odometry(conn, 10_500_000)
    steps = link_stats(conn, cond=lambda s: s.odometry_received >= 2).control_steps
    send_odometry(conn, 0)  # a new simulation run
    text = wait_msg(conn, "STATUSTEXT", cond=lambda m: "clock" in m.text)
    assert text is not None
    stats = link_stats(conn, cond=lambda s: s.odometry_received >= 3)
    assert stats.control_steps == steps + 1
