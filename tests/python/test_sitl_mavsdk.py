"""MAVSDK, a real MAVLink SDK, against the SITL (the PyPI package `mavsdk`,
pinned in requirements-dev.txt: MAVSDK's C++ library through ctypes, no
mavsdk_server), with the plant at --speed 6.

The ArduSub face (the default): MAVSDK sees an ArduPilot autopilot; the
flight-mode name, the parameters (C cast, integers as their numbers),
health "armable", arm, a go-to 8 m behind and a mission with home as item 0
(MissionRaw, as MAVSDK's own QGroundControl-plan import makes it for
ArduPilot) work. Its mode-setting calls (hold, start_mission, a go-to out of
GUIDED) are refused by MAVSDK itself for an ArduPilot submarine
(cpp/src/mavsdk/core/system_impl.cpp, make_command_ardupilot_mode: no case
for MAV_TYPE_SUBMARINE, "Cannot translate flight mode to ArduPilot mode"),
so the test sends those two commands as MAVSDK's MavlinkDirect plugin lets a
user: DO_SET_MODE GUIDED and MISSION_START. MAVSDK's health_all_ok holds with
the navigation and goes false when it stops (the SITL process, whose loop
sends the ODOMETRY, paused with SIGSTOP: the firmware's failsafe), then back.

The generic face (MAV_PROFILE 1): MAVSDK sends PX4's custom modes, which the
firmware maps: hold, Mission (upload, start, progress to the end) and go-to
work through MAVSDK's own calls; the HEARTBEAT carries the mode in PX4's
encoding, so MAVSDK names it (HOLD, MISSION, OFFBOARD); parameters are byte-wise.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mavsdk  # requirements-dev.txt pins it
import pytest
from mavsdk import Autopilot, ComponentType, Configuration, ConnectionResult, Mavsdk
from mavsdk.plugins.action import Action, ActionError, ActionResult
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
from mavsdk.plugins.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw import MissionRaw, MissionRawError
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import FlightMode, Telemetry
from sitl_harness import REPO, SitlProcess

SPEED = 6.0
M_PER_DEG = 111319.49079327357


def _until(what: str, cond: Callable[[], Any], timeout: float = 30.0) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"{what}: not within {timeout:g} s (wall)")


class Sim:
    """The simulated clock, s, from AUVMPC_MPC_STATUS (the project's dialect loaded into MavlinkDirect)."""

    def __init__(self, direct: MavlinkDirect):
        direct.load_custom_xml((REPO / "firmware/protocol/auvmpc.xml").read_text())
        self.t = 0.0
        self._keep = direct.subscribe_message("AUVMPC_MPC_STATUS", self._on)

    def _on(self, msg: Any, *_: Any) -> None:
        self.t = json.loads(msg.fields_json)["time_usec"] * 1e-6


def _connect(port: int) -> tuple[Mavsdk, Any]:
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    assert m.add_any_connection(f"tcpout://127.0.0.1:{port}") == ConnectionResult.SUCCESS
    system = m.first_autopilot(20.0)
    assert system is not None, "no autopilot within 20 s"
    return m, system


def _command(direct: MavlinkDirect, command: int, *p: float) -> None:
    """COMMAND_LONG through MavlinkDirect (MAVSDK's way to send what its plugins do not)."""
    params = list(p) + [0.0] * (7 - len(p))
    fields = {"target_system": 1, "target_component": 1, "command": command, "confirmation": 0,
              **{f"param{i + 1}": v for i, v in enumerate(params)}}
    direct.send_message(MavlinkMessage(message_name="COMMAND_LONG", system_id=0, component_id=0,
                                       target_system_id=1, target_component_id=1, fields_json=json.dumps(fields)))


def _local_north_east(tel: Telemetry) -> tuple[float, float]:
    p = tel.position_velocity_ned().position
    return p.north_m, p.east_m


def test_mavsdk_ardusub_face(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    m = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        t0 = time.monotonic()
        m, system = _connect(sitl.port)
        assert system.autopilot_type() == Autopilot.ARDUPILOT
        tel, act, par, raw, direct = Telemetry(system), Action(system), Param(system), MissionRaw(system), \
            MavlinkDirect(system)
        sim = Sim(direct)
        # every parameter, integers as their numbers (ArduPilot's C cast: MPC_O_NP is not 1109393408)
        allp = par.get_all_params()
        t_params = time.monotonic() - t0
        ints = {p.name: p.value for p in allp.int_params}
        assert len(allp.int_params) + len(allp.float_params) > 100
        assert 1 <= ints["MPC_O_NP"] <= 100, ints["MPC_O_NP"]
        par.set_param_int("MIS_LOC_SCALE", 5)
        assert par.get_param_int("MIS_LOC_SCALE") == 5
        # POSHOLD (16) is a copter's PosHold in MAVSDK's table (flight_mode.cpp): POSCTL
        _until("flight mode POSCTL", lambda: tel.flight_mode() == FlightMode.POSCTL)
        _until("health armable", lambda: tel.health().is_armable and tel.health().is_local_position_ok)
        # every health flag (telemetry_impl.cpp): gyro, accel, mag, local and global position from SYS_STATUS,
        # home from HOME_POSITION; the global position is the navigation's with the origin (the GPS bits)
        _until("health all ok", tel.health_all_ok)
        act.arm()
        _until("armed", tel.armed)
        # MAVSDK's own mode calls: refused by MAVSDK for a submarine, nothing sent
        with pytest.raises(ActionError) as err:
            act.hold()
        assert err.value.result == ActionResult.UNKNOWN
        # GUIDED by DO_SET_MODE (MavlinkDirect): MAVSDK names it OFFBOARD, and its go-to then sends
        # DO_REPOSITION alone (action_impl.cpp: no mode change when already in its go-to mode)
        _command(direct, 176, 1.0, 4.0)
        _until("flight mode OFFBOARD (GUIDED)", lambda: tel.flight_mode() == FlightMode.OFFBOARD)
        yaw = math.radians(tel.attitude_euler().yaw_deg)
        pos = tel.position()
        north, east = -8.0 * math.cos(yaw), -8.0 * math.sin(yaw)
        n0, e0 = _local_north_east(tel)
        t_go = sim.t
        act.goto_location(pos.latitude_deg + north / M_PER_DEG,
                          pos.longitude_deg + east / (M_PER_DEG * math.cos(math.radians(pos.latitude_deg))),
                          pos.absolute_altitude_m, math.nan)
        _until("within 1.5 m of the go-to target", lambda: math.hypot(_local_north_east(tel)[0] - n0 - north,
                                                                    _local_north_east(tel)[1] - e0 - east) < 1.5,
               timeout=60.0)
        t_goto = sim.t - t_go
        assert 0.0 < t_goto < 45.0, t_goto
        # a mission with home as item 0 (ArduPilot's convention, MissionRaw)
        home = tel.home()
        here = tel.position()
        lat = lambda n: round((here.latitude_deg + n / M_PER_DEG) * 1e7)
        lon = lambda e: round((here.longitude_deg + e / (M_PER_DEG * math.cos(math.radians(here.latitude_deg))))
                              * 1e7)
        rel_alt = -tel.position_velocity_ned().position.down_m  # above home (negative: below the surface)
        # MAVSDK wants one item current (mavlink_mission_transfer_client.cpp): home
        items = [RawItem(0, 0, 16, 1, 1, 0, 0, 0, 0, round(home.latitude_deg * 1e7), round(home.longitude_deg * 1e7),
                         home.absolute_altitude_m, 0),
                 RawItem(1, 3, 16, 0, 1, 0, 0, 0, math.nan, lat(4.0), lon(0.0), rel_alt, 0),
                 RawItem(2, 3, 16, 0, 1, 0, 0, 0, math.nan, lat(4.0), lon(4.0), rel_alt, 0)]
        raw.upload_mission(items)
        back = raw.download_mission()
        assert [(i.seq, i.command, i.x, i.y) for i in back] == [(i.seq, i.command, i.x, i.y) for i in items]
        with pytest.raises(MissionRawError):
            raw.start_mission()  # MAVSDK's set_flight_mode(Mission): the same refusal for a submarine
        t_m = sim.t
        _command(direct, 300)  # MISSION_START
        _until("flight mode MISSION (AUTO)", lambda: tel.flight_mode() == FlightMode.MISSION)
        _until("the mission flown", lambda: raw.mission_progress().current == 3 or raw.is_mission_finished(),
               timeout=90.0)
        t_mission = sim.t - t_m
        # navigation stops (the SITL's feed paused): the failsafe; SYS_STATUS no longer claims the
        # navigation's sensors or the global position, and MAVSDK's flags go false; they come back with it
        t_stop = time.monotonic()
        os.kill(sitl.proc.pid, signal.SIGSTOP)
        try:
            _until("health not all ok without navigation", lambda: not tel.health_all_ok(), timeout=20.0)
            t_fs = time.monotonic() - t_stop
            h = tel.health()
            assert not h.is_global_position_ok and not h.is_local_position_ok and not h.is_armable, h
        finally:
            os.kill(sitl.proc.pid, signal.SIGCONT)
        _until("health all ok again", tel.health_all_ok, timeout=30.0)
        print(f"\nMAVSDK {mavsdk.__version__}, ArduSub face: connect to {len(ints)} int + "
              f"{len(allp.float_params)} float parameters {t_params:.2f} s (wall); go-to 8 m behind within "
              f"1.5 m {t_goto:.1f} s; mission (2 waypoints, 4 m legs) {t_mission:.1f} s (sim); health false "
              f"{t_fs:.1f} s (wall) after the navigation stopped")
    finally:
        if m is not None:
            m.destroy()
        rc = sitl.stop()
    assert rc == 0


def _heartbeat(sitl: SitlProcess) -> Any:
    """The firmware's HEARTBEAT, seen by pymavlink (MAVSDK keeps the autopilot of its first, and
    names no mode on the generic face: it reads the custom mode as PX4's, flight_mode.cpp)."""
    from sitl_harness import gcs, wait_msg
    conn = gcs(sitl.url, sysid=244)
    try:
        return wait_msg(conn, "HEARTBEAT", cond=lambda h: h.get_srcSystem() == 1, timeout=5.0)
    finally:
        conn.close()


def _generic(sitl: SitlProcess) -> tuple[Mavsdk, Any]:
    """The SITL switched to the generic face (MAV_PROFILE 1), then a new MAVSDK session on it."""
    sitl.out.expect(r"new state: origin", 30)
    m, system = _connect(sitl.port)
    # PARAM_SET by MavlinkDirect: MAVSDK's set_param_int would wait for a C-cast echo, and the
    # echo of this one comes in the new face's byte-wise encoding
    fields = {"target_system": 1, "target_component": 1, "param_id": "MAV_PROFILE", "param_value": 1.0,
              "param_type": 6}  # MAV_PARAM_TYPE_INT32, the value cast (the face it is sent to)
    MavlinkDirect(system).send_message(MavlinkMessage("PARAM_SET", 0, 0, 1, 1, json.dumps(fields)))
    _until("the generic heartbeat", lambda: _heartbeat(sitl).autopilot == 0,  # MAV_AUTOPILOT_GENERIC
           timeout=20.0)
    m.destroy()
    m, system = _connect(sitl.port)  # a new session: MAVSDK takes the autopilot from its first heartbeat
    assert system.autopilot_type() == Autopilot.GENERIC
    return m, system


def test_mavsdk_generic_face(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    m = None
    try:
        m, system = _generic(sitl)
        tel, act, par, mis = Telemetry(system), Action(system), Param(system), Mission(system)
        par.set_param_int("MIS_LOC_SCALE", 6)  # byte-wise now (mavlink_parameter_client.cpp)
        assert par.get_param_int("MIS_LOC_SCALE") == 6
        assert 1 <= par.get_param_int("MPC_O_NP") <= 100
        _until("health armable", lambda: tel.health().is_armable)
        act.arm()
        _until("armed", tel.armed)
        act.hold()  # PX4's AUTO.LOITER (DO_SET_MODE main 4 in param2, sub 3 in param3): POSHOLD
        # the HEARTBEAT in PX4's encoding (AUTO.LOITER), which MAVSDK names (flight_mode.cpp)
        assert _heartbeat(sitl).custom_mode == (4 << 16) | (3 << 24)
        _until("flight mode HOLD", lambda: tel.flight_mode() == FlightMode.HOLD)
        here = tel.position()
        k = M_PER_DEG * math.cos(math.radians(here.latitude_deg))
        alt = here.relative_altitude_m
        # fly-through waypoints (hold 0), an acceptance radius, no speed (test_mavsdk_mission_speeds has them)
        wp = lambda n, e: MissionItem(latitude_deg=here.latitude_deg + n / M_PER_DEG,
                                      longitude_deg=here.longitude_deg + e / k, relative_altitude_m=alt,
                                      is_fly_through=True, acceptance_radius_m=1.0)
        plan = MissionPlan([wp(4.0, 0.0), wp(4.0, 4.0)])
        mis.upload_mission(plan)
        mis.start_mission()  # PX4's AUTO.MISSION: AUTO
        assert _heartbeat(sitl).custom_mode == (4 << 16) | (4 << 24)
        _until("flight mode MISSION", lambda: tel.flight_mode() == FlightMode.MISSION)
        _until("the mission flown", mis.is_mission_finished, timeout=90.0)
        assert mis.mission_progress().current == 2
        act.goto_location(here.latitude_deg, here.longitude_deg, here.absolute_altitude_m, math.nan)
        _until("flight mode OFFBOARD (GUIDED)", lambda: tel.flight_mode() == FlightMode.OFFBOARD)
        _until("back within 1.5 m", lambda: math.hypot((tel.position().latitude_deg - here.latitude_deg) * M_PER_DEG,
                                                     (tel.position().longitude_deg - here.longitude_deg) * k) < 1.5,
               timeout=60.0)
    finally:
        if m is not None:
            m.destroy()
        rc = sitl.stop()
    assert rc == 0


SPEED_TOL = 0.10  # the speed measured on a leg's middle within 10 % of the one asked


def test_mavsdk_mission_speeds(tmp_path: Path) -> None:
    """MAVSDK's Mission plugin with a speed on two items: it sends a DO_CHANGE_SPEED after each
    (mission_impl.cpp, convert_to_int_items), taken anywhere; the mission is downloaded with the
    speeds as set, started, finished, and each leg is flown at the speed set on the item before it."""
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    m = None
    try:
        m, system = _generic(sitl)
        tel, act, mis = Telemetry(system), Action(system), Mission(system)
        _until("health armable", lambda: tel.health().is_armable)
        act.arm()
        _until("armed", tel.armed)
        act.hold()
        _until("flight mode HOLD", lambda: tel.flight_mode() == FlightMode.HOLD)
        here = tel.position()
        k = M_PER_DEG * math.cos(math.radians(here.latitude_deg))
        n0, e0 = _local_north_east(tel)
        alt = here.relative_altitude_m
        # A (4 m north) sets 0.3 m/s from there, B (6 m on) 0.6 m/s, C 8 m east of B
        pts = [(4.0, 0.0), (10.0, 0.0), (10.0, 8.0)]
        speeds = [0.3, 0.6, math.nan]
        plan = MissionPlan([MissionItem(latitude_deg=here.latitude_deg + n / M_PER_DEG,
                                        longitude_deg=here.longitude_deg + e / k, relative_altitude_m=alt,
                                        is_fly_through=True, acceptance_radius_m=1.0, speed_m_s=v)
                            for (n, e), v in zip(pts, speeds)])
        mis.upload_mission(plan)
        # read back as sent: MAVSDK takes a speed item only as it writes one (param1 1, param3 < 0, param4 0)
        back = mis.download_mission().mission_items
        assert len(back) == 3
        assert [round(i.speed_m_s, 3) for i in back[:2]] == [0.3, 0.6], back
        track: list[tuple[int, float, float, float, float]] = []  # current item, north, east, v north, v east
        mis.start_mission()
        _until("flight mode MISSION", lambda: tel.flight_mode() == FlightMode.MISSION)

        def sample() -> bool:
            pv = tel.position_velocity_ned()
            track.append((mis.mission_progress().current, pv.position.north_m - n0, pv.position.east_m - e0,
                          pv.velocity.north_m_s, pv.velocity.east_m_s))
            return mis.is_mission_finished()

        _until("the mission flown", sample, timeout=120.0)
        assert mis.mission_progress().current == 3
        measured = []
        for leg, (a, b, v) in enumerate([(pts[0], pts[1], speeds[0]), (pts[1], pts[2], speeds[1])]):
            length = math.hypot(b[0] - a[0], b[1] - a[1])
            ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
            # the speed along the leg (LOCAL_POSITION_NED's velocity: m per simulated s) on its middle,
            # clear of the corners' speed changes
            mid = [vn * ux + ve * uy for cur, n, e, vn, ve in track
                   if cur == leg + 1 and 0.25 * length <= (n - a[0]) * ux + (e - a[1]) * uy <= 0.65 * length]
            assert len(mid) >= 10, f"{len(mid)} samples on the middle of leg {leg + 1}"
            got = sum(mid) / len(mid)
            measured.append(got)
            assert abs(got - v) <= SPEED_TOL * v, (leg + 1, got, v)
        print(f"\nMAVSDK {mavsdk.__version__}, Mission plugin with speeds: leg A-B asked 0.30 m/s, flew "
              f"{measured[0]:.3f}; leg B-C asked 0.60 m/s, flew {measured[1]:.3f} (the mean along-track velocity on the leg's 25-65 %)")
    finally:
        if m is not None:
            m.destroy()
        rc = sitl.stop()
    assert rc == 0
