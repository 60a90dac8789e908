"""The standard modes protocol and GUIDED's global and yaw targets flown: the
real-time SITL (sped up, the plant moving the vehicle), MAVProxy 1.8.75
switching modes by name, and a second TCP ground station (pymavlink) that
watches CURRENT_MODE follow MAVProxy's `mode`, enumerates the modes as
QGroundControl would, and sends SET_POSITION_TARGET_GLOBAL_INT and a yaw
target, each reached within a bound.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from sitl_harness import MAVPROXY, MavProxy, SitlProcess, gcs, mavutil, wait_msg

pytestmark = pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is installed by requirements-dev.txt")

ORIGIN = (46.4530, 6.5880, 372.0)  # the SITL's default origin of a new state folder
M_PER_DEG = 111319.49079327357     # WGS-84 equatorial metres per degree (the firmware's flat earth)
POS_YAW = 0b100111111000           # type_mask: position and yaw
POS_ONLY = POS_YAW | 1024          # ... yaw ignored (the heading of the way there)


def _current(conn, custom: int):
    return wait_msg(conn, "CURRENT_MODE", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == custom)


def test_mavproxy_modes_current_mode_guided_global_and_yaw(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=6.0)
    mp = None
    gs = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        mp = MavProxy(sitl.url, tmp_path)
        gs = gcs(sitl.url, sysid=251)
        assert gs.wait_heartbeat(timeout=10) is not None
        mp.out.expect(r"Mode POSHOLD", 30)
        assert _current(gs, 16).standard_mode == mavutil.mavlink.MAV_STANDARD_MODE_POSITION_HOLD

        # the modes as a ground station without our custom modes learns them (QGroundControl asks one by one)
        names = {}
        for index in range(1, 10):
            gs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE, 0, 435, index, 0, 0, 0, 0, 0)
            m = wait_msg(gs, "AVAILABLE_MODES", cond=lambda m, i=index: m.mode_index == i)
            assert m.number_modes == 9
            names[m.custom_mode] = m.mode_name
        assert names == {16: "POSHOLD", 3: "AUTO", 4: "GUIDED", 7: "CIRCLE", 19: "MANUAL", 0: "STABILIZE",
                         2: "ALT_HOLD", 9: "SURFACE", 1: "ACRO"}
        # ... and MAVProxy names the same numbers the same way (ArduSub's)
        assert {mavutil.mode_mapping_bynumber(mavutil.mavlink.MAV_TYPE_SUBMARINE)[k] for k in names} == \
            set(names.values())

        mp.cmd("arm throttle")
        wait_msg(gs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.base_mode & 128)
        # CURRENT_MODE follows MAVProxy's `mode`
        mp.cmd("mode GUIDED")
        assert _current(gs, 4).standard_mode == mavutil.mavlink.MAV_STANDARD_MODE_NON_STANDARD

        # a guided global goto: 8 m north, 3 m east of home, 2 m deep (altitude above home -2)
        lat0, lon0, _ = ORIGIN
        lat = round((lat0 + 8.0 / M_PER_DEG) * 1e7)
        lon = round((lon0 + 3.0 / (M_PER_DEG * math.cos(math.radians(lat0)))) * 1e7)
        gs.mav.set_position_target_global_int_send(0, 1, 1, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                   POS_ONLY, lat, lon, -2.0, 0, 0, 0, 0, 0, 0, 0, 0)
        wait_msg(gs, "STATUSTEXT", cond=lambda m: "guided: target reached" in m.text, timeout=90)
        gp = wait_msg(gs, "GLOBAL_POSITION_INT", cond=lambda m: m.get_srcSystem() == 1)
        north = (gp.lat - round(lat0 * 1e7)) * 1e-7 * M_PER_DEG
        east = (gp.lon - round(lon0 * 1e7)) * 1e-7 * M_PER_DEG * math.cos(math.radians(lat0))
        assert math.hypot(north - 8.0, east - 3.0) < 1.5 and abs(gp.relative_alt * 1e-3 + 2.0) < 1.0

        # a guided yaw: hold the position, turn to 1.2 rad (east-north-east); reached within 0.05 rad
        gs.mav.set_position_target_local_ned_send(0, 1, 1, mavutil.mavlink.MAV_FRAME_LOCAL_OFFSET_NED, POS_YAW,
                                                  0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 1.2, 0)
        att = wait_msg(gs, "ATTITUDE", cond=lambda m: m.get_srcSystem() == 1 and abs(m.yaw - 1.2) < 0.05,
                       timeout=90)
        assert abs(att.yaw - 1.2) < 0.05
        pos = wait_msg(gs, "LOCAL_POSITION_NED", cond=lambda m: m.get_srcSystem() == 1)
        assert math.hypot(pos.x - north, pos.y - east) < 1.5  # turned where it was
        # a yaw beyond a full turn is refused and named
        gs.mav.set_position_target_local_ned_send(0, 1, 1, mavutil.mavlink.MAV_FRAME_LOCAL_OFFSET_NED, POS_YAW,
                                                  0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 9.0, 0)
        mp.out.expect(r"AP: position target refused: yaw out of range", 30)

        mp.cmd("mode POSHOLD")
        assert _current(gs, 16) is not None
        assert "failsafe" not in "".join(sitl.out.seen)
    finally:
        if mp is not None:
            mp.close()
        if gs is not None:
            gs.close()
        rc = sitl.stop()
    assert rc == 0
