"""Mission protocol of the POSIX firmware: upload, read-back, refusals, flying it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from auvmpc.trajectories import PATH_DEFAULTS, Path
from fw_harness import (
    collect,
    command,
    link_stats,
    mavlink,
    send_odometry,
    wait_msg,
)

WPS = [(10.0, 0.0, 2.0), (10.0, 10.0, 2.0), (-3.25, 7.5, 0.0)]
HOME = (0.0, 0.0, 0.0)  # item 0 in the ArduSub face (ArduPilot's convention): home, kept, never flown
LOCAL = mavlink.MAV_FRAME_LOCAL_NED
WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT


def item(seq: int, x: float, y: float, z: float, frame: int = LOCAL, cmd: int = WAYPOINT,
         accept: float = 0.0) -> tuple:
    return (1, 1, seq, frame, cmd, 0, 1, 0.0, accept, 0.0, 0.0, round(x * 1e4), round(y * 1e4), z, 0)


def upload(conn: Any, wps: list[tuple[float, float, float]]) -> Any:
    """Upload through the protocol: answer each MISSION_REQUEST_INT; return the MISSION_ACK."""
    conn.mav.mission_count_send(1, 1, len(wps), 0)
    while True:
        m = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"])
        assert m is not None, "upload stalled"
        if m.get_type() == "MISSION_ACK":
            return m
        conn.mav.mission_item_int_send(*item(m.seq, *wps[m.seq]))


def download(conn: Any) -> list[Any]:
    conn.mav.mission_request_list_send(1, 1, 0)
    count = wait_msg(conn, "MISSION_COUNT")
    assert count is not None
    items = []
    for seq in range(count.count):
        conn.mav.mission_request_int_send(1, 1, seq, 0)
        it = wait_msg(conn, "MISSION_ITEM_INT", cond=lambda m, s=seq: m.seq == s)
        assert it is not None
        items.append(it)
    conn.mav.mission_ack_send(1, 1, mavlink.MAV_MISSION_ACCEPTED, 0)
    return items


def test_upload_and_read_back(conn: Any) -> None:
    ack = upload(conn, WPS)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    items = download(conn)
    assert len(items) == len(WPS)
    for it, (x, y, z) in zip(items, WPS):
        assert it.frame == LOCAL and it.command == WAYPOINT
        assert it.x == round(x * 1e4) and it.y == round(y * 1e4) and it.z == z
    # Reading past the end is refused with the protocol's answer.
    conn.mav.mission_request_int_send(1, 1, 7, 0)
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_INVALID_SEQUENCE


def test_out_of_order_items_are_dropped_and_re_requested(conn: Any) -> None:
    before = link_stats(conn).mission_rejected
    conn.mav.mission_count_send(1, 1, 2, 0)
    assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 0
    conn.mav.mission_item_int_send(*item(1, 1.0, 1.0, 1.0))  # seq 1 before seq 0
    again = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"])
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 0
    conn.mav.mission_item_int_send(*item(0, 1.0, 1.0, 1.0))
    assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 1
    conn.mav.mission_item_int_send(*item(1, 2.0, 2.0, 1.0))
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert link_stats(conn, cond=lambda s: s.mission_rejected > before).mission_rejected == before + 1
    assert len(download(conn)) == 2


def test_bad_items_and_counts_are_refused_and_the_old_mission_kept(conn: Any) -> None:
    assert upload(conn, WPS).type == mavlink.MAV_MISSION_ACCEPTED
    before = link_stats(conn).mission_rejected
    cases = [
        (item(1, 2e5, 0.0, 1.0), mavlink.MAV_MISSION_INVALID_PARAM5_X),
        (item(1, 0.0, -2e5, 1.0), mavlink.MAV_MISSION_INVALID_PARAM6_Y),
        (item(1, 0.0, 0.0, math.nan), mavlink.MAV_MISSION_INVALID_PARAM7),
        (item(1, 0.0, 0.0, 1.0, frame=mavlink.MAV_FRAME_GLOBAL), mavlink.MAV_MISSION_UNSUPPORTED_FRAME),
        (item(1, 0.0, 0.0, 1.0, cmd=mavlink.MAV_CMD_NAV_LAND), mavlink.MAV_MISSION_UNSUPPORTED),
    ]
    for it, expected in cases:  # item 0 is home (not checked): the bad item is item 1
        conn.mav.mission_count_send(1, 1, 2, 0)
        assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 0
        conn.mav.mission_item_int_send(*item(0, *HOME))
        assert wait_msg(conn, "MISSION_REQUEST_INT").seq == 1
        conn.mav.mission_item_int_send(*it)
        assert wait_msg(conn, "MISSION_ACK").type == expected
    conn.mav.mission_count_send(1, 1, 1000, 0)
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_NO_SPACE
    # An item nobody asked for.
    conn.mav.mission_item_int_send(*item(0, 0.0, 0.0, 1.0))
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_DENIED
    assert link_stats(conn, cond=lambda s: s.mission_rejected >= before + 7).mission_rejected == before + 7
    items = download(conn)  # the mission uploaded first is still there
    assert [(i.x, i.y) for i in items] == [(round(x * 1e4), round(y * 1e4)) for x, y, _ in WPS]


def test_mission_is_flown_with_current_and_reached(conn: Any) -> None:
    assert upload(conn, [HOME] + WPS).type == mavlink.MAV_MISSION_ACCEPTED
    conn.mav.param_set_send(1, 1, b"TRAJ_SOURCE", 1, mavlink.MAV_PARAM_TYPE_INT32)
    assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "TRAJ_SOURCE").param_value == 1
    conn.mav.param_set_send(1, 1, b"MIS_SPEED", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 1.0
    send_odometry(conn, 0, pos=(0.0, 0.0, 2.0))
    assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=30.0).result == mavlink.MAV_RESULT_ACCEPTED
    assert command(conn, mavlink.MAV_CMD_MISSION_START, timeout=30.0).result == mavlink.MAV_RESULT_ACCEPTED
    # The reference is the C path (auvmpc/reference.h) from the pose at the start through the items,
    # with the MIS_* limits; the host's copy of it (float, as the firmware) gives the same target bit
    # for bit after the same eight control steps (it starts from rest: a jerk-limited ramp).
    path = Path(points=[list(w) for w in WPS], speed=1.0, precision="float",
                **{k: float(np.float32(v)) for k, v in PATH_DEFAULTS.items()})
    path.start(np.array([0.0, 0.0, 2.0, 0.0, 0.0]))
    for k in range(1, 9):
        send_odometry(conn, k * 500_000, pos=(0.0, 0.0, 2.0))
        path.update(k * 0.5, np.array([0.0, 0.0, 2.0, 0.0, 0.0]), 0.5, 40)
    want = tuple(float(np.float32(v)) for v in path._now[:3])
    assert 0.3 < want[0] < 4.0 and want[1:] == (0.0, 2.0)  # moving north, slower than cruise at first
    # Generous deadlines: under QEMU on a loaded machine the eight steps and the 5 Hz target
    # stream (HAL clock) take their time.
    tgt = wait_msg(conn, "POSITION_TARGET_LOCAL_NED", timeout=60.0, cond=lambda m: (m.x, m.y, m.z) == want)
    assert tgt is not None, want
    hb = wait_msg(conn, "HEARTBEAT", timeout=30.0)
    assert hb.custom_mode == mavlink.AUVMPC_MODE_AUTO and hb.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    # Navigation puts the vehicle on waypoint 1 (the first after home): reached, current moves to 2.
    send_odometry(conn, 9 * 500_000, pos=(9.6, 0.2, 2.1))
    got = collect(conn, ["MISSION_ITEM_REACHED", "MISSION_CURRENT"],
                  until=lambda ms: any(m.get_type() == "MISSION_CURRENT" and m.seq == 2 for m in ms), timeout=30.0)
    assert [m.seq for m in got if m.get_type() == "MISSION_ITEM_REACHED"] == [1]
    cur = [m for m in got if m.get_type() == "MISSION_CURRENT"][-1]
    assert cur.seq == 2 and cur.total == 4 and cur.mission_state == mavlink.MISSION_STATE_ACTIVE
    # Start without a mission is refused once it is cleared.
    conn.mav.mission_clear_all_send(1, 1, 0)
    assert wait_msg(conn, "MISSION_ACK").type == mavlink.MAV_MISSION_ACCEPTED
    assert command(conn, mavlink.MAV_CMD_MISSION_START).result == mavlink.MAV_RESULT_DENIED
