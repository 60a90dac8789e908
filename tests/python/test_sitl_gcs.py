"""Conformance of the ArduSub face with the ground stations people use: the
sequences QGroundControl's ArduSub support and Cockpit send, as their sources
show them (docs/sitl.md names the lines), replayed with pymavlink against the
real-time SITL (sped up, the plant moving the vehicle, a water surface).

QGroundControl (src/FirmwarePlugin/APM/APMFirmwarePlugin.cc, ArduSubFirmwarePlugin.cc,
src/Vehicle/InitialConnectStateMachine.cc): connect, AUTOPILOT_VERSION, the
parameter download, mission/fence/rally lists, REQUEST_DATA_STREAM, DO_SET_MODE,
arm, the joystick in ALT_HOLD (MANUAL_CONTROL, z 0..1000), "go to location"
(DO_REPOSITION as COMMAND_INT, GLOBAL, CHANGE_MODE, AMSL altitude), a mission
with home as item 0, a DO_CHANGE_SPEED and a waypoint yaw, started the way
startMission() does (GUIDED, arm, MISSION_START).

Cockpit (src/libs/vehicle/mavlink/vehicle.ts, vehicle-factory.ts): a vehicle
for an ArduPilot heartbeat of a submarine, the parameter list, REQUEST_MESSAGE
HOME_POSITION, setMode (DO_SET_MODE), arm, goTo (DO_REPOSITION as COMMAND_INT
with its own use of the params), a mission with home as item 0 (its altitude
in mm), startMission (ALT_HOLD, arm, MISSION_START), setCruiseSpeed.

The measures (connect to parameters loaded, the go-to 8 m behind, the mission)
are printed (pytest -s) and written in docs/sitl.md.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import pytest
from sitl_harness import SitlProcess, gcs, mavutil, wait_msg

mav = mavutil.mavlink
M_PER_DEG = 111319.49079327357  # the firmware's flat earth (WGS-84 equatorial metres per degree)
SPEED = 6.0  # the SITL's speed-up


def _from_fw(kind):
    return lambda m: m.get_srcSystem() == 1 and (kind is None or m.get_type() == kind)


def _cmd(conn: Any, command: int, *p: float, timeout: float = 20.0) -> Any:
    params = list(p) + [0.0] * (7 - len(p))
    conn.mav.command_long_send(1, 1, command, 0, *params)
    return wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == command, timeout=timeout)


def _cmd_int(conn: Any, command: int, frame: int, p1: float, p2: float, p3: float, p4: float, x: int, y: int,
             z: float) -> Any:
    conn.mav.command_int_send(1, 1, frame, command, 0, 0, p1, p2, p3, p4, x, y, z)
    return wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == command)


def _heartbeat(conn: Any, cond=lambda m: True, timeout: float = 20.0) -> Any:
    return wait_msg(conn, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and cond(m), timeout=timeout)


def _sim_time(conn: Any) -> float:
    """The navigation (simulated) clock, s: the last control step's time."""
    return wait_msg(conn, "AUVMPC_MPC_STATUS").time_usec * 1e-6


def _pos(conn: Any) -> Any:
    return wait_msg(conn, "LOCAL_POSITION_NED", cond=lambda m: m.get_srcSystem() == 1)


def _param_download(conn: Any) -> dict[str, Any]:
    conn.mav.param_request_list_send(1, 0)
    got: dict[str, Any] = {}
    total = None
    end = time.monotonic() + 60.0
    while time.monotonic() < end and (total is None or len(got) < total):
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if m is not None:
            got[m.param_id] = m
            total = m.param_count
    assert total is not None and len(got) == total, f"{len(got)} of {total} parameters"
    return got


def _upload(conn: Any, items: list[tuple]) -> Any:
    """The mission protocol: MISSION_COUNT, each MISSION_REQUEST_INT answered; the MISSION_ACK."""
    conn.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        m = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"])
        if m.get_type() == "MISSION_ACK":
            return m
        frame, cmd, p1, p2, p3, p4, x, y, z = items[m.seq]
        conn.mav.mission_item_int_send(1, 1, m.seq, frame, cmd, 0, 1, p1, p2, p3, p4, x, y, z, 0)


def _global(conn: Any) -> Any:
    return wait_msg(conn, "GLOBAL_POSITION_INT", cond=lambda m: m.get_srcSystem() == 1)


def _offset(gp: Any, north: float, east: float) -> tuple[int, int]:
    lat = gp.lat + round(north / M_PER_DEG * 1e7)
    lon = gp.lon + round(east / (M_PER_DEG * math.cos(math.radians(gp.lat * 1e-7))) * 1e7)
    return lat, lon


def _joystick(conn: Any, seconds: float, x: int = 0, y: int = 0, z: int = 500, r: int = 0) -> None:
    """MANUAL_CONTROL at 10 Hz (wall clock) for a while, ArduSub's convention."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        conn.mav.manual_control_send(1, x, y, z, r, 0)
        conn.recv_match(blocking=True, timeout=0.1)


def _connect_checks(conn: Any, t0: float) -> float:
    """What both stations do first; returns the time from connect to parameters loaded, s."""
    hb = _heartbeat(conn)
    # QGroundControl's FirmwarePluginManager and Cockpit's vehicle factory pick ArduSub on these two
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == mav.MAV_TYPE_SUBMARINE
    assert _cmd(conn, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0
    av = wait_msg(conn, "AUTOPILOT_VERSION")
    v = av.flight_sw_version
    assert (v >> 24, (v >> 16) & 0xFF, v & 0xFF) == (4, 1, 255)  # ArduSub 4.1, official: Sub 4.x metadata
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert not av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    assert bytes(av.flight_custom_version).startswith(b"auvmpc")
    text = wait_msg(conn, "STATUSTEXT", cond=lambda m: "auvmpc-fw" in m.text)
    assert "ArduSub" in text.text
    params = _param_download(conn)
    t_params = time.monotonic() - t0
    # ArduPilot's encoding: an integer parameter's value is its number (C cast), not its bytes
    np_ = params["MPC_O_NP"]
    assert np_.param_type == mav.MAV_PARAM_TYPE_INT32 and np_.param_value == round(np_.param_value) < 1000
    return t_params


def _status_checks(conn: Any) -> None:
    st = wait_msg(conn, "SYS_STATUS", cond=lambda m: m.get_srcSystem() == 1, timeout=10)
    # the navigation's sensors, and with the origin (the SITL sets one) its global position: the GPS bits
    nav = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL | mav.MAV_SYS_STATUS_AHRS |
           mav.MAV_SYS_STATUS_SENSOR_GPS)
    assert st.onboard_control_sensors_present & nav == nav
    assert st.onboard_control_sensors_enabled & nav == nav
    assert st.onboard_control_sensors_health & nav == nav
    # no fence: not present, and not breached (MAVProxy's "fence breach" reads the health bit)
    assert not st.onboard_control_sensors_present & mav.MAV_SYS_STATUS_GEOFENCE
    assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK  # armable
    assert wait_msg(conn, "GPS_RAW_INT", cond=_from_fw(None)).fix_type == mav.GPS_FIX_TYPE_3D_FIX
    assert wait_msg(conn, "VFR_HUD", cond=_from_fw(None)) is not None
    assert wait_msg(conn, "SCALED_PRESSURE2", cond=_from_fw(None)).press_abs >= 1013.0
    assert wait_msg(conn, "EXTENDED_SYS_STATE", cond=_from_fw(None)) is not None
    assert wait_msg(conn, "SERVO_OUTPUT_RAW", cond=_from_fw(None)).servo1_raw == 1500  # disarmed: neutral


def test_qgroundcontrol_ardusub_sequence(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    conn = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        t0 = time.monotonic()
        conn = gcs(sitl.url, sysid=255)
        t_params = _connect_checks(conn, t0)
        # InitialConnectStateMachine: the mission, fence and rally lists
        for mtype, n in ((0, 0), (1, 0), (2, 0)):
            conn.mav.mission_request_list_send(1, 1, mtype)
            assert wait_msg(conn, "MISSION_COUNT", cond=lambda m, t=mtype: m.mission_type == t).count == n
        # APMFirmwarePlugin::initializeStreamRates: REQUEST_DATA_STREAM per stream
        for sid, hz in ((mav.MAV_DATA_STREAM_RAW_SENSORS, 2), (mav.MAV_DATA_STREAM_EXTENDED_STATUS, 2),
                        (mav.MAV_DATA_STREAM_RC_CHANNELS, 2), (mav.MAV_DATA_STREAM_POSITION, 3),
                        (mav.MAV_DATA_STREAM_EXTRA1, 10), (mav.MAV_DATA_STREAM_EXTRA2, 10),
                        (mav.MAV_DATA_STREAM_EXTRA3, 3)):
            conn.mav.request_data_stream_send(1, 1, sid, hz, 1)
        t = time.monotonic()
        n = 0
        while n < 4 and time.monotonic() - t < 6.0:  # EXTENDED_STATUS at 2 Hz: SYS_STATUS twice a second
            if conn.recv_match(type="SYS_STATUS", blocking=True, timeout=0.5) is not None:
                n += 1
        assert n >= 4 and time.monotonic() - t < 4.0
        _status_checks(conn)

        # the flight-mode menu (Vehicle::setFlightMode -> DO_SET_MODE), disarmed as a pilot does, then arm
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 2).result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 2) is not None
        assert _cmd(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        assert _heartbeat(conn, lambda m: m.base_mode & 128 and m.custom_mode == 2) is not None

        # the joystick in ALT_HOLD: down (z 0) a few metres, then the depth held while moving forward
        _joystick(conn, 0.6, z=0)
        z_down = _pos(conn).z
        assert z_down > 0.8, z_down
        _joystick(conn, 2.0)  # neutral: the depth is held (the vehicle settles on it)
        p1 = _pos(conn)
        _joystick(conn, 2.5, x=600)
        p2 = _pos(conn)
        assert math.hypot(p2.x - p1.x, p2.y - p1.y) > 1.0, (p1, p2)
        assert abs(p2.z - p1.z) < 0.5, (p1.z, p2.z)  # held while surging (a vertical drift would leave)

        # "go to location" 8 m behind the vehicle: DO_REPOSITION as QGroundControl sends it
        att = wait_msg(conn, "ATTITUDE", cond=_from_fw(None))
        gp = _global(conn)
        lat, lon = _offset(gp, -8.0 * math.cos(att.yaw), -8.0 * math.sin(att.yaw))
        here = _pos(conn)
        target = (here.x - 8.0 * math.cos(att.yaw), here.y - 8.0 * math.sin(att.yaw))
        t_go = _sim_time(conn)
        ack = _cmd_int(conn, mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL, -1.0,
                       mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0.0, math.nan, lat, lon, gp.alt * 1e-3)
        assert ack.result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 4) is not None
        wait_msg(conn, "LOCAL_POSITION_NED", timeout=90,
                 cond=lambda m: m.get_srcSystem() == 1 and math.hypot(m.x - target[0], m.y - target[1]) < 1.5)
        t_goto = _sim_time(conn) - t_go
        assert t_goto < 45.0, t_goto  # with a turn in place first: 60-120 s

        # a mission as QGroundControl writes it for ArduPilot: home, DO_CHANGE_SPEED, two waypoints,
        # the last with a yaw of 90 degrees (param4); relative altitudes are depths below home
        home = wait_msg(conn, "HOME_POSITION", timeout=10)
        gp = _global(conn)
        w1 = _offset(gp, 6.0, 0.0)
        w2 = _offset(gp, 6.0, 5.0)
        rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        items = [(mav.MAV_FRAME_GLOBAL, 16, 0, 0, 0, 0, home.latitude, home.longitude, home.altitude * 1e-3),
                 (mav.MAV_FRAME_MISSION, 178, 1, 1.0, -1, 0, 0, 0, 0),
                 (rel, 16, 0, 0, 0, math.nan, w1[0], w1[1], -1.5),
                 (rel, 16, 0, 0, 0, 90.0, w2[0], w2[1], -1.5)]
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        # startMission(): GUIDED (already), armed, MISSION_START
        t_m = _sim_time(conn)
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 3) is not None
        assert wait_msg(conn, "MISSION_CURRENT", cond=lambda m: m.seq == 2).total == 4
        reached = [wait_msg(conn, "MISSION_ITEM_REACHED", timeout=120).seq for _ in range(2)]
        assert reached == [2, 3]
        t_mission = _sim_time(conn) - t_m
        # the last item's yaw (90 degrees) is where the path ends
        yaw = wait_msg(conn, "ATTITUDE", timeout=120,
                       cond=lambda m: m.get_srcSystem() == 1 and abs(m.yaw - math.pi / 2) < 0.1).yaw
        assert abs(yaw - math.pi / 2) < 0.1
        print(f"\nQGC sequence: connect to parameters loaded {t_params:.2f} s (wall); go-to 8 m behind "
              f"within 1.5 m in {t_goto:.1f} s; mission (2 waypoints, 1 m/s) flown in {t_mission:.1f} s (sim)")
        assert "failsafe" not in "".join(sitl.out.seen)
    finally:
        if conn is not None:
            conn.close()
        rc = sitl.stop()
    assert rc == 0


def test_cockpit_sequence(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    conn = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        t0 = time.monotonic()
        conn = gcs(sitl.url, sysid=255)
        _connect_checks(conn, t0)
        # vehicle.ts: SET_MESSAGE_INTERVAL, REQUEST_MESSAGE HOME_POSITION (fetchHomeWaypoint)
        assert _cmd(conn, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, 50_000).result == 0
        assert _cmd(conn, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION).result == 0
        home = wait_msg(conn, "HOME_POSITION")
        _status_checks(conn)
        # setMode (DO_SET_MODE, custom) and arm (COMPONENT_ARM_DISARM 1, 0)
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 19).result == 0
        assert _cmd(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0).result == 0
        assert _heartbeat(conn, lambda m: m.base_mode & 128 and m.custom_mode == 19) is not None
        _joystick(conn, 1.2, z=0)  # down below the surface in MANUAL
        assert _pos(conn).z > 0.5
        # goTo: GUIDED, then DO_REPOSITION (COMMAND_INT, GLOBAL; param2 is Cockpit's acceptance radius)
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4).result == 0
        gp = _global(conn)
        lat, lon = _offset(gp, 5.0, 0.0)
        here = _pos(conn)
        ack = _cmd_int(conn, mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL, 0, 2, 0, math.nan, lat, lon,
                       gp.alt * 1e-3)
        assert ack.result == 0
        wait_msg(conn, "LOCAL_POSITION_NED", timeout=90,
                 cond=lambda m: m.get_srcSystem() == 1 and math.hypot(m.x - here.x - 5.0, m.y - here.y) < 1.5)
        # the mission: clearMissions, home (altitude in mm, as fetchHomeWaypoint copies it), two waypoints
        conn.mav.mission_clear_all_send(1, 1, 0)
        assert wait_msg(conn, "MISSION_ACK").type == mav.MAV_MISSION_ACCEPTED
        gp = _global(conn)
        w1, w2 = _offset(gp, 0.0, 5.0), _offset(gp, -4.0, 5.0)
        rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
        items = [(rel, 16, 0, 0, 0, 0, home.latitude, home.longitude, float(home.altitude)),
                 (rel, 16, 0, 0, 0, 0, w1[0], w1[1], -1.0), (rel, 16, 0, 0, 0, 0, w2[0], w2[1], -1.0)]
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        # startMission(): resetMode (ALT_HOLD), arm (already), MISSION_START (0, 0)
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 2).result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 2) is not None
        assert _cmd(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0).result == 0
        assert _cmd(conn, mav.MAV_CMD_MISSION_START, 0, 0).result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 3) is not None
        # setCruiseSpeed during the mission (DO_CHANGE_SPEED 1, speed, -1, 0)
        assert _cmd(conn, mav.MAV_CMD_DO_CHANGE_SPEED, 1, 1.0, -1, 0).result == 0
        reached = [wait_msg(conn, "MISSION_ITEM_REACHED", timeout=120).seq for _ in range(2)]
        assert reached == [1, 2]
        # pauseMission(): POSHOLD
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 16).result == 0
        assert _heartbeat(conn, lambda m: m.custom_mode == 16) is not None
        assert "failsafe" not in "".join(sitl.out.seen)
    finally:
        if conn is not None:
            conn.close()
        rc = sitl.stop()
    assert rc == 0


@pytest.mark.parametrize("face", ["generic"])
def test_generic_face_bytewise_params_and_px4_modes(tmp_path: Path, face: str) -> None:
    """MAV_PROFILE 1: a generic autopilot, byte-wise parameters (announced), PX4's custom modes
    (what MAVSDK sends a non-ArduPilot vehicle) mapped to the nearest mode."""
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    conn = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        conn = gcs(sitl.url, sysid=245)
        _heartbeat(conn)
        conn.mav.param_set_send(1, 1, b"MAV_PROFILE", 1.0, mav.MAV_PARAM_TYPE_REAL32)
        pv = wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MAV_PROFILE")
        import struct
        assert struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 1  # now byte-wise
        assert _heartbeat(conn, lambda m: m.autopilot == mav.MAV_AUTOPILOT_GENERIC) is not None
        assert _cmd(conn, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0
        av = wait_msg(conn, "AUTOPILOT_VERSION")
        assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
        assert not av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        # an INT32 parameter set byte-wise, read back byte-wise
        wire = struct.unpack("<f", struct.pack("<i", 7))[0]
        conn.mav.param_set_send(1, 1, b"MIS_LOC_SCALE", wire, mav.MAV_PARAM_TYPE_INT32)
        pv = wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_LOC_SCALE")
        assert struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 7
        # arm, PX4 "hold" (AUTO.LOITER) -> POSHOLD, "position" (POSCTL) -> POSHOLD, "altitude" -> ALT_HOLD,
        # "land" (AUTO.LAND) -> SURFACE; the HEARTBEAT names the mode in force in PX4's encoding too
        # (POSHOLD as AUTO.LOITER, GUIDED as OFFBOARD), with base_mode's custom-mode flag
        assert _cmd(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
        px4 = lambda main, sub=0: (main << 16) | (sub << 24)  # noqa: E731
        # (the mode itself in CURRENT_MODE: ArduSub's numbers, the dialect's AUVMPC_MODE)
        for custom, want, mode in ((px4(2), px4(2), 2), (px4(4, 3), px4(4, 3), 16), (px4(3), px4(4, 3), 16),
                                   (px4(1), px4(1), 19), (px4(6), px4(6), 4), (px4(4, 6), px4(4, 6), 9)):
            assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, float(custom)).result == 0
            assert _heartbeat(conn, lambda m, w=want: m.custom_mode == w and
                              m.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) is not None
            assert wait_msg(conn, "CURRENT_MODE", cond=lambda m, c=mode: m.custom_mode == c) is not None
        # PX4 "mission" (AUTO.MISSION) without a mission: refused as AUTO is; RTL: no such mode here
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, 1, float(px4(4, 4))).result == mav.MAV_RESULT_DENIED
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, 1, float(px4(4, 5))).result == mav.MAV_RESULT_DENIED
    finally:
        if conn is not None:
            conn.close()
        rc = sitl.stop()
    assert rc == 0
