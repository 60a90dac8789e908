"""Ground-station conventions of the firmware, pymavlink against
the POSIX firmware with hand-made navigation: parameters by name whatever
their param_type, global-frame missions around a settable origin, the
mission distance limit, missions and origin in storage, modes by SET_MODE,
DO_SET_MODE (COMMAND_LONG and COMMAND_INT), GUIDED targets, MANUAL_CONTROL
and its timeout, message intervals, PROTOCOL_VERSION, AUTOPILOT_VERSION, and
several TCP clients at once, one of which dies in the middle of a frame."""

from __future__ import annotations

import math
import random
import socket
import time
from pathlib import Path
from typing import Any

import pytest
from fw_harness import (
    FirmwareProcess,
    collect,
    command,
    connect,
    mavlink,
    read_param,
    send_odometry,
    wait_msg,
)

REAL, INT, U8 = mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_UINT8
LAT0, LON0, ALT0_MM = 464530000, 65880000, 372000
M_PER_E7 = 0.011131884502145034


# fw and conn: conftest.py's (a POSIX firmware on free ports with its own storage).
pytestmark = pytest.mark.usefixtures("posix_fw")


def set_param(conn: Any, name: str, value: float, ptype: int) -> Any:
    conn.mav.param_set_send(1, 1, name.encode(), value, ptype)
    return wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == name)


def set_origin(conn: Any) -> None:
    conn.mav.set_gps_global_origin_send(1, LAT0, LON0, ALT0_MM, 0)
    o = wait_msg(conn, "GPS_GLOBAL_ORIGIN")
    assert o is not None and (o.latitude, o.longitude, o.altitude) == (LAT0, LON0, ALT0_MM)


def upload(conn: Any, items: list[tuple]) -> Any:
    """items: (frame, x, y, z, param2)."""
    conn.mav.mission_count_send(1, 1, len(items), 0)
    for _ in items:
        r = wait_msg(conn, "MISSION_REQUEST_INT")
        assert r is not None
        f, x, y, z, p2 = items[r.seq]
        conn.mav.mission_item_int_send(1, 1, r.seq, f, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, p2, 0.0, 0.0,
                                       x, y, z, 0)
    return wait_msg(conn, "MISSION_ACK")


def download(conn: Any) -> list[Any]:
    conn.mav.mission_request_list_send(1, 1, 0)
    n = wait_msg(conn, "MISSION_COUNT").count
    out = []
    for k in range(n):
        conn.mav.mission_request_int_send(1, 1, k, 0)
        out.append(wait_msg(conn, "MISSION_ITEM_INT", cond=lambda m, k=k: m.seq == k))
    return out


def arm(conn: Any, t_us: int = 1000, pos=(0.0, 5.0, 0.0)) -> None:
    send_odometry(conn, t_us, pos=pos)
    assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mavlink.MAV_RESULT_ACCEPTED


def heartbeat(conn: Any, cond=lambda m: True) -> Any:
    return wait_msg(conn, "HEARTBEAT", timeout=4.0, cond=lambda m: m.get_srcSystem() == 1 and cond(m))


# ------------------------------------------------------------------ parameters


def test_param_set_by_name_whatever_the_type(conn: Any) -> None:
    rng = random.Random(12)
    # an INT32 sent as REAL32 (MAVProxy), as INT32 (QGroundControl), as a type nobody uses
    for sent in (REAL, INT, mavlink.MAV_PARAM_TYPE_UINT16):
        v = rng.randint(1, 30)
        echo = set_param(conn, "MPC_O_NP", v, sent)
        assert echo.param_value == v and echo.param_type == INT
    # REAL32 for an integer is rounded as ArduPilot does; range-checked after conversion
    assert set_param(conn, "MPC_O_NP", 12.4, REAL).param_value == 12
    assert set_param(conn, "MPC_O_NP", 41.0, REAL).param_value == 12  # above 40: refused, old value echoed
    # a fractional value with an integer type is malformed C-cast: refused
    assert set_param(conn, "MPC_O_NP", 13.5, INT).param_value == 12
    # UINT8 flag sent as REAL32; 2 is out of range
    echo = set_param(conn, "MPC_USE_CUR", 0.0, REAL)
    assert echo.param_value == 0 and echo.param_type == U8
    assert set_param(conn, "MPC_USE_CUR", 2.0, REAL).param_value == 0
    # REAL32 sent as INT32 keeps its value
    echo = set_param(conn, "MIS_SPEED", 2.0, INT)
    assert echo.param_value == 2.0 and echo.param_type == REAL


# -------------------------------------------------------------------- missions


def test_global_missions_origin_limit_and_storage(tmp_path: Path) -> None:
    storage = tmp_path / "m.storage"
    fw = FirmwareProcess(storage)
    conn = connect(fw)
    try:
        g = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        item = (g, LAT0 + 900, LON0 + 1300, -2.0, 0.0)
        # item 0 is home in the ArduSub face (ArduPilot's convention): kept as sent, never checked nor flown
        home = (mavlink.MAV_FRAME_GLOBAL, 0, 0, 0.0, 0.0)
        # no origin yet: a global item cannot be placed
        assert upload(conn, [home, item]).type == mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        set_origin(conn)
        hp = wait_msg(conn, "HOME_POSITION", timeout=8.0)
        assert (hp.latitude, hp.longitude, hp.altitude) == (LAT0, LON0, ALT0_MM)
        local = (mavlink.MAV_FRAME_LOCAL_NED, 30000, -20000, 1.5, 2.0)  # 3 m, -2 m at the spec's 1e4
        amsl = (mavlink.MAV_FRAME_GLOBAL_INT, LAT0 - 450, LON0, 372.0 - 3.0, 0.0)  # 3 m deep
        assert upload(conn, [home, item, local, amsl]).type == mavlink.MAV_MISSION_ACCEPTED
        got = download(conn)
        assert [(m.frame, m.x, m.y, m.z, m.param2) for m in got] == [home, item, local, amsl]
        # far outside MIS_MAX_DIST (1000 m): refused, the STATUSTEXT names the item and the distance
        far = (g, LAT0 + 200_000, LON0, -1.0, 0.0)  # 2.2 km north
        conn.mav.mission_count_send(1, 1, 3, 0)
        for _ in range(3):
            r = wait_msg(conn, "MISSION_REQUEST_INT")
            f, x, y, z, p2 = [home, item, far][r.seq]
            conn.mav.mission_item_int_send(1, 1, r.seq, f, 16, 0, 1, 0, p2, 0, 0, x, y, z, 0)
            if r.seq == 2:
                break
        msgs = collect(conn, ["MISSION_ACK", "STATUSTEXT"],
                       until=lambda ms: any(m.get_type() == "MISSION_ACK" for m in ms))
        assert [m.type for m in msgs if m.get_type() == "MISSION_ACK"] == [mavlink.MAV_MISSION_INVALID]
        text = " ".join(m.text for m in msgs if m.get_type() == "STATUSTEXT")
        assert "mission item 2: 2226 m > MIS_MAX_DIST 1000" in text
        assert len(download(conn)) == 4  # the old mission is kept
        # the vehicle's global position follows from the origin
        send_odometry(conn, 1000, pos=(10.0, -4.0, 2.5))
        gp = wait_msg(conn, "GLOBAL_POSITION_INT", cond=lambda m: m.relative_alt == -2500)
        assert abs((gp.lat - LAT0) * M_PER_E7 - 10.0) < 0.02
        assert abs((gp.lon - LON0) * M_PER_E7 * math.cos(math.radians(46.453)) + 4.0) < 0.02
        assert gp.alt == ALT0_MM - 2500
    finally:
        conn.close()
        assert fw.stop() == 0
    # mission and origin survive a restart
    fw2 = FirmwareProcess(storage)
    c2 = connect(fw2)
    try:
        got = download(c2)
        assert [(m.frame, m.x, m.y, m.z) for m in got] == [(f, x, y, z) for f, x, y, z, _ in [home, item, local, amsl]]
        assert command(c2, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN).result == 0
        assert wait_msg(c2, "GPS_GLOBAL_ORIGIN").latitude == LAT0
    finally:
        c2.close()
        fw2.stop()


def test_local_scale_parameter_reads_mavproxy_items(conn: Any) -> None:
    # MAVProxy 1.8.75 sends local x, y * 1e7; MIS_LOC_SCALE 7 reads them as metres, read back unchanged
    assert set_param(conn, "MIS_LOC_SCALE", 7, REAL).param_value == 7
    it = (mavlink.MAV_FRAME_LOCAL_NED, 20 * 10**7, -3 * 10**7, 1.0, 0.0)
    home = (mavlink.MAV_FRAME_GLOBAL, 0, 0, 0.0, 0.0)  # item 0: home (the ArduSub face)
    assert upload(conn, [home, it]).type == mavlink.MAV_MISSION_ACCEPTED
    assert (download(conn)[1].x, download(conn)[1].y) == (it[1], it[2])
    arm(conn)
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_AUTO).result == 0
    # 60 s of navigation: the path turns toward the point and ramps up (jerk-limited, reference.h)
    for k in range(1, 121):
        send_odometry(conn, 1000 + k * 500_000)
    tgt = wait_msg(conn, "POSITION_TARGET_LOCAL_NED", cond=lambda m: m.x > 1.0, timeout=10.0)
    # heading for (20, -3) m from (0, 5): the reference is on that line, metres away, not kilometres
    assert 1.0 < tgt.x < 21.0 and -3.5 < tgt.y < 5.0


# ----------------------------------------------------------------------- modes


def test_modes_by_set_mode_do_set_mode_and_command_int(conn: Any) -> None:
    hb = heartbeat(conn)
    assert hb.custom_mode == mavlink.AUVMPC_MODE_POSHOLD and hb.base_mode & 1
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    # disarmed: no trajectory mode (GUIDED, the pilot modes and POSHOLD are taken, as ArduSub does)
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_CIRCLE).result == \
        mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    arm(conn)
    # SET_MODE, acknowledged as ArduPilot does (command = 11)
    conn.mav.set_mode_send(1, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mavlink.AUVMPC_MODE_GUIDED)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == 11)
    assert ack.result == 0
    hb = heartbeat(conn, lambda m: m.custom_mode == mavlink.AUVMPC_MODE_GUIDED)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_GUIDED_ENABLED and hb.base_mode & 128
    # DO_SET_MODE as COMMAND_INT
    conn.mav.command_int_send(1, 1, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 1, mavlink.AUVMPC_MODE_CIRCLE, 0, 0,
                              0, 0, 0)
    assert wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE).result == 0
    hb = heartbeat(conn, lambda m: m.custom_mode == mavlink.AUVMPC_MODE_CIRCLE)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    # AUTO without a mission; an unknown mode number
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_AUTO).result == mavlink.MAV_RESULT_DENIED
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, 5).result == mavlink.MAV_RESULT_DENIED  # ArduSub has no 5
    # base_mode flags only (no custom mode): manual input -> MANUAL
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED).result == 0
    assert heartbeat(conn, lambda m: m.custom_mode == mavlink.AUVMPC_MODE_MANUAL) is not None
    # disarm: POSHOLD
    assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == 0
    assert heartbeat(conn, lambda m: m.custom_mode == mavlink.AUVMPC_MODE_POSHOLD) is not None


def test_guided_targets_drive_the_reference(conn: Any) -> None:
    set_origin(conn)
    arm(conn)
    # not in GUIDED: refused with a STATUSTEXT
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                 6.0, 5.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "not armed in GUIDED" in m.text) is not None
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_GUIDED).result == 0
    assert set_param(conn, "GUID_SPEED", 1.0, REAL).param_value == 1.0
    # the vehicle stays put in this test: no leash, so that the reference goes all the way
    assert set_param(conn, "MIS_LEASH", 0.0, REAL).param_value == 0.0
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                 6.0, 5.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    # the jerk-limited path from (0, 5, 0) to (6, 5, 1): on the line after 10 s, at rest there after 30 s
    for k in range(1, 21):
        send_odometry(conn, 1000 + k * 500_000)
    mid = wait_msg(conn, "POSITION_TARGET_LOCAL_NED", cond=lambda m: 0.05 < m.x < 5.9, timeout=8.0)
    assert abs(mid.y - 5.0) < 1e-3 and abs(mid.z - mid.x / 6.0) < 0.02
    for k in range(21, 61):
        send_odometry(conn, 1000 + k * 500_000)
    tgt = wait_msg(conn, "POSITION_TARGET_LOCAL_NED", cond=lambda m: m.x > 5.99, timeout=8.0)
    assert abs(tgt.y - 5.0) < 1e-3 and abs(tgt.z - 1.0) < 0.01
    # DO_REPOSITION as COMMAND_INT, global: 20 m north of home, 3 m deep
    conn.mav.command_int_send(1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_DO_REPOSITION,
                              0, 0, -1, 0, 0, 0, LAT0 + round(20 / M_PER_E7), LON0, -3.0)
    assert wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == mavlink.MAV_CMD_DO_REPOSITION).result == 0
    for k in range(61, 181):  # 60 s: the turn toward the point, 15 m at up to 1 m/s, the stop
        send_odometry(conn, 1000 + k * 500_000, pos=(6.0, 5.0, 1.0))
    tgt = wait_msg(conn, "POSITION_TARGET_LOCAL_NED", cond=lambda m: m.x > 19.9, timeout=8.0)
    assert abs(tgt.x - 20.0) < 0.05 and abs(tgt.y) < 0.05 and abs(tgt.z - 3.0) < 0.05
    # the vehicle at the target: reached
    send_odometry(conn, 1000 + 181 * 500_000, pos=(20.0, 0.2, 3.0))
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "guided: target reached" in m.text) is not None
    # a target beyond MIS_MAX_DIST is refused and named
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111111000,
                                                 5000.0, 0.0, 1.0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "STATUSTEXT", cond=lambda m: "position target: 5000 m > MIS_MAX_DIST" in m.text) is not None


def test_manual_control_moves_the_reference_and_times_out_to_hold(conn: Any) -> None:
    arm(conn)
    assert set_param(conn, "MAN_TMO", 0.5, REAL).param_value == 0.5
    assert command(conn, mavlink.MAV_CMD_DO_SET_MODE, 1, mavlink.AUVMPC_MODE_MANUAL).result == 0
    # full forward stick: the reference runs ahead at MAN_SPEED (0.5 m/s, 0.25 m per step of
    # 0.5 s) from the vehicle, which stays put here, up to its leash of 2 s of travel (1 m)
    errors = []
    for k in range(1, 7):
        conn.mav.manual_control_send(1, 1000, 0, 500, 0, 0)  # ArduSub's z: 500 is neutral
        t = 1000 + k * 500_000
        send_odometry(conn, t)
        st = wait_msg(conn, "AUVMPC_MPC_STATUS", cond=lambda m, t=t: m.time_usec == t)
        assert st.flags & mavlink.AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING
        errors.append(st.tracking_error)
    assert errors[:3] == pytest.approx([0.25, 0.5, 0.75], abs=1e-4)
    assert errors[3:] == pytest.approx([1.0, 1.0, 1.0], abs=1e-4)
    # sticks quiet: POSHOLD after MAN_TMO (wall clock)
    assert wait_msg(conn, "STATUSTEXT", timeout=5.0, cond=lambda m: "pilot input lost" in m.text) is not None
    assert heartbeat(conn, lambda m: m.custom_mode == mavlink.AUVMPC_MODE_POSHOLD) is not None


# --------------------------------------------------------- discovery, streams


def test_versions_capabilities_and_message_intervals(conn: Any) -> None:
    assert command(conn, mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1).result == 0
    pv = wait_msg(conn, "PROTOCOL_VERSION")
    assert (pv.version, pv.min_version, pv.max_version) == (200, 200, 200)
    assert command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0
    caps = wait_msg(conn, "AUTOPILOT_VERSION").capabilities
    for c in ("MAVLINK2", "PARAM_ENCODE_C_CAST", "MISSION_INT", "COMMAND_INT", "SET_POSITION_TARGET_LOCAL_NED",
              "SET_POSITION_TARGET_GLOBAL_INT"):
        assert caps & getattr(mavlink, "MAV_PROTOCOL_CAPABILITY_" + c), c
    for c in ("FTP", "MISSION_FENCE", "MISSION_RALLY", "MISSION_FLOAT", "SET_ATTITUDE_TARGET", "TERRAIN",
              "FLIGHT_TERMINATION"):
        assert not caps & getattr(mavlink, "MAV_PROTOCOL_CAPABILITY_" + c), c
    # SYS_STATUS at 10 Hz instead of 1 Hz, then off, then the default
    sys_id = mavlink.MAVLINK_MSG_ID_SYS_STATUS
    assert command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, sys_id, 100_000).result == 0
    assert command(conn, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, sys_id).result == 0
    assert wait_msg(conn, "MESSAGE_INTERVAL").interval_us == 100_000
    t0 = time.monotonic()
    n = len(collect(conn, ["SYS_STATUS"], until=lambda ms: len(ms) >= 8, timeout=5.0))
    assert n >= 8 and time.monotonic() - t0 < 4.0  # 8 in well under the 8 s of 1 Hz
    assert command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, sys_id, -1).result == 0
    assert command(conn, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, sys_id).result == 0
    assert wait_msg(conn, "MESSAGE_INTERVAL").interval_us == -1
    assert command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, sys_id, 0).result == 0
    assert command(conn, mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, sys_id).result == 0
    assert wait_msg(conn, "MESSAGE_INTERVAL").interval_us == 1_000_000
    # a message without a stream (NAV_CONTROLLER_OUTPUT: not sent by this firmware)
    assert command(conn, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 62, 1000).result == mavlink.MAV_RESULT_DENIED


# --------------------------------------------------------------- several clients


def test_several_clients_and_one_dying_mid_frame(fw: FirmwareProcess) -> None:
    nav = connect(fw)       # a navigation feed
    gcs1 = connect(fw)      # two ground stations
    gcs2 = connect(fw)
    try:
        send_odometry(nav, 1000)
        assert command(gcs1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        # everyone sees the vehicle armed; the navigation feed was not evicted
        for c in (nav, gcs1, gcs2):
            assert heartbeat(c, lambda m: m.base_mode & 128) is not None
        for k in range(1, 4):
            send_odometry(nav, 1000 + k * 500_000)
        assert wait_msg(gcs2, "AUVMPC_MPC_STATUS", cond=lambda m: m.time_usec == 1000 + 3 * 500_000) is not None
        # a raw client sends the first half of a PARAM_REQUEST_READ and dies
        frame = gcs1.mav.param_request_read_encode(1, 1, b"MIS_SPEED", -1).pack(gcs1.mav)
        for cut in (5, len(frame) - 1):
            s = socket.create_connection(("127.0.0.1", fw.mavlink_port))
            s.sendall(frame[:cut])
            time.sleep(0.05)  # let the firmware read the half frame before the peer goes
            s.close()
            # the next client's first request is answered
            fresh = connect(fw)
            try:
                m = read_param(fresh, "SPI_RADIUS")
                assert m is not None and m.param_value == 10.0
            finally:
                fresh.close()
        # interleaved halves from two live clients: both requests answered
        a = socket.create_connection(("127.0.0.1", fw.mavlink_port))
        b = socket.create_connection(("127.0.0.1", fw.mavlink_port))
        fa = gcs1.mav.param_request_read_encode(1, 1, b"MIS_SPEED", -1).pack(gcs1.mav)
        fb = gcs1.mav.param_request_read_encode(1, 1, b"MAN_SPEED", -1).pack(gcs1.mav)
        a.sendall(fa[:9])
        b.sendall(fb[:13])
        time.sleep(0.05)
        a.sendall(fa[9:])
        b.sendall(fb[13:])
        got = collect(gcs2, ["PARAM_VALUE"], until=lambda ms: {m.param_id for m in ms} >= {"MIS_SPEED", "MAN_SPEED"})
        assert {m.param_id for m in got} >= {"MIS_SPEED", "MAN_SPEED"}
        a.close()
        b.close()
        assert fw.alive()
    finally:
        for c in (nav, gcs1, gcs2):
            c.close()


def test_udp_out(tmp_path: Path) -> None:
    from pymavlink import mavutil

    gcs = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="auvmpc", source_system=250)
    port = gcs.port.getsockname()[1]
    fw = FirmwareProcess(tmp_path / "u.storage", extra=["--udp-out", f"127.0.0.1:{port}"])
    try:
        hb = wait_msg(gcs, "HEARTBEAT", timeout=5.0)
        assert hb is not None and hb.type == mavlink.MAV_TYPE_SUBMARINE
        # replies go back over UDP to where the ground station sends from
        gcs.mav.param_request_read_send(1, 1, b"MIS_SPEED", -1)
        assert wait_msg(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED") is not None
    finally:
        gcs.close()
        assert fw.stop() == 0
