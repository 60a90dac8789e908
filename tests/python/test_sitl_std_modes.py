"""The MAVLink standard modes protocol and GUIDED's position targets (
what QGroundControl needs beside MAVProxy's conventions), pymavlink against the
POSIX firmware with hand-made navigation.

AVAILABLE_MODES on MAV_CMD_REQUEST_MESSAGE (all at once with param2 = 0, one by
one as QGroundControl asks), CURRENT_MODE streamed and on every change,
MAV_CMD_DO_SET_STANDARD_MODE (COMMAND_LONG and COMMAND_INT) with its refusals;
SET_POSITION_TARGET_GLOBAL_INT around the global origin, the yaw of the
position targets honoured unless type_mask ignores it, and the refusals
(STATUSTEXT) of targets out of range. test_sitl_mavproxy_std_modes.py flies
them with the plant and MAVProxy.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from fw_harness import collect, command, mavlink, send_odometry, wait_msg

LAT0, LON0, ALT0_MM = 464530000, 65880000, 372000
M_PER_E7 = 0.011131884502145034
AVAILABLE_MODES, CURRENT_MODE = 435, 436
# the modes in their AVAILABLE_MODES order: (custom_mode, standard_mode, properties, name)
MODES = [
    (mavlink.AUVMPC_MODE_POSHOLD, mavlink.MAV_STANDARD_MODE_POSITION_HOLD, 0, "POSHOLD"),
    (mavlink.AUVMPC_MODE_AUTO, mavlink.MAV_STANDARD_MODE_MISSION, 0, "AUTO"),
    (mavlink.AUVMPC_MODE_GUIDED, mavlink.MAV_STANDARD_MODE_NON_STANDARD, 0, "GUIDED"),
    (mavlink.AUVMPC_MODE_CIRCLE, mavlink.MAV_STANDARD_MODE_NON_STANDARD, mavlink.MAV_MODE_PROPERTY_ADVANCED, "CIRCLE"),
    (mavlink.AUVMPC_MODE_MANUAL, mavlink.MAV_STANDARD_MODE_NON_STANDARD, 0, "MANUAL"),
    (mavlink.AUVMPC_MODE_STABILIZE, mavlink.MAV_STANDARD_MODE_NON_STANDARD, 0, "STABILIZE"),
    (mavlink.AUVMPC_MODE_ALT_HOLD, mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD, 0, "ALT_HOLD"),
    (mavlink.AUVMPC_MODE_SURFACE, mavlink.MAV_STANDARD_MODE_NON_STANDARD, 0, "SURFACE"),
    (mavlink.AUVMPC_MODE_ACRO, mavlink.MAV_STANDARD_MODE_NON_STANDARD, mavlink.MAV_MODE_PROPERTY_ADVANCED, "ACRO"),
]
N_MODES = len(MODES)
# type_mask: position and yaw (velocity, acceleration, yaw rate ignored); the same ignoring yaw too
POS_YAW = 0b100111111000
POS_ONLY = POS_YAW | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE

pytestmark = pytest.mark.usefixtures("posix_fw")


def arm(conn: Any, t_us: int = 1000, pos=(0.0, 5.0, 0.0)) -> None:
    send_odometry(conn, t_us, pos=pos)
    assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mavlink.MAV_RESULT_ACCEPTED


def current_mode(conn: Any, custom: int, timeout: float = 4.0) -> Any:
    return wait_msg(conn, "CURRENT_MODE", timeout=timeout, cond=lambda m: m.custom_mode == custom)


def set_standard(conn: Any, standard: int) -> int:
    return command(conn, mavlink.MAV_CMD_DO_SET_STANDARD_MODE, standard).result


def listed(msgs: list[Any]) -> list[tuple]:
    return [(m.custom_mode, m.standard_mode, m.properties, m.mode_name) for m in msgs]


def test_available_modes_all_and_one_by_one(conn: Any) -> None:
    # param2 = 0: every mode after the acknowledgement, indices 1..N of N
    ack = command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, 0)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    got = collect(conn, ["AVAILABLE_MODES"], until=lambda ms: len(ms) >= N_MODES)
    assert [(m.mode_index, m.number_modes) for m in got] == [(k, N_MODES) for k in range(1, N_MODES + 1)]
    assert listed(got) == MODES
    # QGroundControl's way (StandardModes::requestMode): index 1, then the next until mode_index == number_modes
    seen = []
    index = 1
    while True:
        assert command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, index).result == 0
        m = wait_msg(conn, "AVAILABLE_MODES")
        assert m.mode_index == index
        seen.append(m)
        if m.mode_index >= m.number_modes:
            break
        index += 1
        assert index <= N_MODES
    assert listed(seen) == MODES
    # an index beyond the modes, or negative: DENIED, nothing sent
    for bad in (N_MODES + 1, N_MODES + 2.5, -1):
        assert command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, AVAILABLE_MODES, bad).result == \
            mavlink.MAV_RESULT_DENIED
    assert conn.recv_match(type="AVAILABLE_MODES", blocking=True, timeout=0.5) is None
    # the custom modes are the HEARTBEAT's
    hb = wait_msg(conn, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1)
    assert hb.custom_mode == MODES[0][0]


def test_current_mode_streamed_requested_and_on_change(conn: Any) -> None:
    cm = current_mode(conn, mavlink.AUVMPC_MODE_POSHOLD)
    assert cm.standard_mode == mavlink.MAV_STANDARD_MODE_POSITION_HOLD and cm.intended_custom_mode == 0
    # streamed with HEARTBEAT (1 Hz): two more within 4 s
    assert len(collect(conn, ["CURRENT_MODE"], until=lambda ms: len(ms) >= 2, timeout=4.0)) >= 2
    assert command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, CURRENT_MODE).result == 0
    assert wait_msg(conn, "CURRENT_MODE").custom_mode == mavlink.AUVMPC_MODE_POSHOLD
    # a change by DO_SET_MODE: CURRENT_MODE of the new mode (a custom one: standard_mode 0)
    arm(conn)
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_GUIDED).result == 0
    assert current_mode(conn, mavlink.AUVMPC_MODE_GUIDED).standard_mode == mavlink.MAV_STANDARD_MODE_NON_STANDARD
    # a change the firmware makes itself (a disarm returns to POSHOLD)
    assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == 0
    assert current_mode(conn, mavlink.AUVMPC_MODE_POSHOLD).standard_mode == \
        mavlink.MAV_STANDARD_MODE_POSITION_HOLD
    # CURRENT_MODE shares HEARTBEAT's stream: SET_MESSAGE_INTERVAL of 436 sets both
    assert command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, CURRENT_MODE, 200_000).result == 0
    assert len(collect(conn, ["CURRENT_MODE"], until=lambda ms: len(ms) >= 8, timeout=4.0)) >= 8


def test_do_set_standard_mode(conn: Any) -> None:
    # disarmed: MISSION refused as a custom AUTO would be; POSITION_HOLD is where it is
    assert set_standard(conn, mavlink.MAV_STANDARD_MODE_MISSION) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert set_standard(conn, mavlink.MAV_STANDARD_MODE_POSITION_HOLD) == mavlink.MAV_RESULT_ACCEPTED
    arm(conn)
    # MISSION without a mission: DENIED (as AUTO)
    assert set_standard(conn, mavlink.MAV_STANDARD_MODE_MISSION) == mavlink.MAV_RESULT_DENIED
    # standard modes this vehicle has not: FAILED (the protocol's answer)
    for std in (mavlink.MAV_STANDARD_MODE_ORBIT, mavlink.MAV_STANDARD_MODE_CRUISE,
                mavlink.MAV_STANDARD_MODE_SAFE_RECOVERY,
                mavlink.MAV_STANDARD_MODE_LAND, mavlink.MAV_STANDARD_MODE_TAKEOFF,
                mavlink.MAV_STANDARD_MODE_NON_STANDARD, 200):
        assert set_standard(conn, std) == mavlink.MAV_RESULT_FAILED, std
    # a one-item mission, then MISSION: AUTO, in HEARTBEAT and CURRENT_MODE
    conn.mav.mission_count_send(1, 1, 2, 0)
    assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 0  # item 0: home (the ArduSub face)
    conn.mav.mission_item_int_send(1, 1, 0, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1,
                                   0.0, 0.0, 0.0, 0.0, 0, 0, 0.0, 0)
    assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 1
    conn.mav.mission_item_int_send(1, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1,
                                   0.0, 0.0, 0.0, 0.0, 40000, 50000, 1.0, 0)
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert set_standard(conn, mavlink.MAV_STANDARD_MODE_MISSION) == mavlink.MAV_RESULT_ACCEPTED
    hb = wait_msg(conn, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 3)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    assert current_mode(conn, mavlink.AUVMPC_MODE_AUTO).standard_mode == mavlink.MAV_STANDARD_MODE_MISSION
    # as COMMAND_INT: back to POSITION_HOLD
    conn.mav.command_int_send(1, 1, 0, mavlink.MAV_CMD_DO_SET_STANDARD_MODE, 0, 0,
                              mavlink.MAV_STANDARD_MODE_POSITION_HOLD, 0, 0, 0, 0, 0, 0)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == mavlink.MAV_CMD_DO_SET_STANDARD_MODE)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    assert current_mode(conn, mavlink.AUVMPC_MODE_POSHOLD) is not None


def _run(conn: Any, k0: int, k1: int, pos=(0.0, 5.0, 0.0), q=(1.0, 0.0, 0.0, 0.0)) -> int:
    """Control steps k0..k1-1 (0.5 s each) with the vehicle at pos; returns once the last one is done."""
    for k in range(k0, k1):
        send_odometry(conn, 1000 + k * 500_000, pos=pos, q=q)
    t_last = 1000 + (k1 - 1) * 500_000
    assert wait_msg(conn, "AUVMPC_MPC_STATUS", cond=lambda m: m.time_usec == t_last) is not None
    return k1


def _target(conn: Any) -> Any:
    """A POSITION_TARGET_LOCAL_NED sent after the last step (the reference now)."""
    wait_msg(conn, "POSITION_TARGET_LOCAL_NED")
    return wait_msg(conn, "POSITION_TARGET_LOCAL_NED")


def test_global_target_and_yaw_drive_the_reference(conn: Any) -> None:
    tgt_text = "position target refused: "
    arm(conn)
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_GUIDED).result == 0
    # no origin yet: a global target is refused, named
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
                                                 LAT0, LON0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "no origin" in m.text).text.startswith(tgt_text)
    conn.mav.set_gps_global_origin_send(1, LAT0, LON0, ALT0_MM, 0)
    assert wait_msg(conn, "GPS_GLOBAL_ORIGIN").latitude == LAT0
    # no leash (the vehicle stays put here); turns at up to 0.25 rad/s
    for name, value in (("MIS_LEASH", 0.0), ("GUID_SPEED", 1.0), ("MIS_YAWRATE", 0.25)):
        conn.mav.param_set_send(1, 1, name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n).param_value == value
    # refusals: terrain frame, yaw out of range, no position, beyond MIS_MAX_DIST
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, POS_ONLY,
                                                 LAT0, LON0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "unsupported frame" in m.text) is not None
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, POS_YAW,
                                                1.0, 5.0, 0.0, 0, 0, 0, 0, 0, 0, 7.0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "yaw out of range" in m.text) is not None
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_INT, POS_YAW, LAT0, LON0,
                                                 371.0, 0, 0, 0, 0, 0, 0, float("inf"), 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "yaw out of range" in m.text) is not None
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_INT, POS_ONLY | 1, LAT0, LON0,
                                                 371.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "no or bad position" in m.text) is not None
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
                                                 LAT0 + round(3000 / M_PER_E7), LON0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "position target: 3000 m > MIS_MAX_DIST" in m.text)
    # nothing refused above moved the reference: it holds where GUIDED began
    k = _run(conn, 1, 3)
    assert abs(_target(conn).x) < 1e-3

    # a global target, altitude AMSL (GLOBAL_INT): 12 m north, 4 m east of home, 2 m deep, heading east
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_INT, POS_YAW,
                                                 LAT0 + round(12 / M_PER_E7),
                                                 LON0 + round(4 / (M_PER_E7 * math.cos(math.radians(46.453)))),
                                                 372.0 - 2.0, 0, 0, 0, 0, 0, 0, math.pi / 2, 0)
    k = _run(conn, k, k + 120)  # 60 s: the turn, 13 m at up to GUID_SPEED, the stop and the final turn
    tgt = _target(conn)
    assert abs(tgt.x - 12.0) < 0.02 and abs(tgt.y - 4.0) < 0.02 and abs(tgt.z - 2.0) < 0.02
    assert abs(tgt.yaw - math.pi / 2) < 0.01
    # above home (GLOBAL_RELATIVE_ALT_INT), yaw ignored by type_mask: the heading of the way there
    k = _run(conn, k, k + 1, pos=(12.0, 4.0, 2.0))  # the vehicle where the path starts
    conn.mav.set_position_target_global_int_send(0, 1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, POS_ONLY,
                                                 LAT0 + round(2 / M_PER_E7), LON0 + 0, -3.0, 0, 0, 0, 0, 0, 0,
                                                 1.0, 0)
    k = _run(conn, k, k + 120, pos=(12.0, 4.0, 2.0))
    tgt = _target(conn)
    assert abs(tgt.x - 2.0) < 0.02 and abs(tgt.y) < 0.02 and abs(tgt.z - 3.0) < 0.02
    heading_of_leg = math.atan2(0.0 - 4.0, 2.0 - 12.0)
    assert abs(math.remainder(tgt.yaw - heading_of_leg, 2 * math.pi)) < 0.01
    # a yaw alone (LOCAL_OFFSET_NED 0 0 0): turn in place to -2 rad
    k = _run(conn, k, k + 1, pos=(2.0, 0.0, 3.0))
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_OFFSET_NED, POS_YAW,
                                                0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, -2.0, 0)
    k = _run(conn, k, k + 60, pos=(2.0, 0.0, 3.0))
    tgt = _target(conn)
    assert abs(tgt.x - 2.0) < 0.02 and abs(tgt.y) < 0.02 and abs(tgt.yaw + 2.0) < 0.01
    # body frame: yaw relative to the vehicle's heading (here north, q = identity): +0.5 rad, 1 m ahead
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_BODY_OFFSET_NED, POS_YAW,
                                                1.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0.5, 0)
    _run(conn, k, k + 60, pos=(2.0, 0.0, 3.0))
    tgt = _target(conn)
    assert abs(tgt.x - 3.0) < 0.02 and abs(tgt.y) < 0.02 and abs(tgt.yaw - 0.5) < 0.01
