"""MAVProxy 1.8.75 against the real-time SITL (`python -m hil_sim sitl`, sped
up), as a user drives it: one session with the navigation feed (the SITL
itself), MAVProxy and a second ground station on TCP, and a third listening
to the UDP out, all at once.

MAVProxy sets an INT32 and a UINT8 parameter (it sends REAL32 for both),
loads a local-frame and a global-frame WPL file and reads them back with
`wp list` unchanged, arms, switches modes by name (its names come from the
HEARTBEAT's custom_mode: ArduSub's numbering for a submarine), flies both
missions in AUTO, flies a guided goto, and holds.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from sitl_harness import MAVPROXY, MavProxy, SitlProcess, gcs, mavutil, wait_msg

pytestmark = pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is installed by requirements-dev.txt")

ORIGIN = (46.4530, 6.5880, 372.0)  # the SITL's default origin of a new state folder
M_PER_DEG = 111319.49079327357     # WGS-84 equatorial metres per degree (the firmware's flat earth)


def _wpl(path: Path, frame: int, items: list[tuple[float, float, float]]) -> None:
    # line 0 is home (ArduPilot's convention, the ArduSub face's): kept, never flown
    lines = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{ORIGIN[0]:.8f}\t{ORIGIN[1]:.8f}\t{ORIGIN[2]:.6f}\t1"]
    for i, (x, y, z) in enumerate(items, start=1):
        # param2: acceptance radius 2 m (the vehicle cuts corners by about 1 m at 1 m/s)
        lines.append(f"{i}\t0\t{frame}\t16\t0\t2\t0\t0\t{x:.8f}\t{y:.8f}\t{z:.6f}\t1")
    path.write_text("\n".join(lines) + "\n")


def _listed(mp: MavProxy, n: int) -> list[tuple[float, ...]]:
    """The items `wp list` prints after home: command frame x y z."""
    mp.cmd("wp list")
    mp.out.expect(rf"Requesting {n + 1} waypoints", 30)
    got = []
    for _ in range(n):
        m = mp.out.expect(r"^16 (\d+) ([-0-9.]+) ([-0-9.]+) ([-0-9.]+) p1=0.0 p2=2.0 ", 30)
        got.append((float(m.group(1)), float(m.group(2)), float(m.group(3)), float(m.group(4))))
    return got


def _fly_mission(mp: MavProxy, obs, n: int, what: str) -> None:
    """mode AUTO by name, then every item reached (seen by the UDP ground station)."""
    mp.cmd("mode AUTO")
    mp.out.expect(r"DO_SET_MODE: ACCEPTED|Mode AUTO|AUTO>", 30)
    hb = wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 3)
    assert mavutil.mode_string_v10(hb) == "AUTO"  # the function MAVProxy names modes with
    reached = set()
    try:
        while len(reached) < n:
            m = wait_msg(obs, "MISSION_ITEM_REACHED", timeout=60.0)
            reached.add(m.seq)
    except AssertionError as exc:
        raise AssertionError(f"{what}: reached {sorted(reached)} of {n}; MAVProxy: {mp.out.drain()}") from exc
    assert reached == set(range(1, n + 1)), what  # item 0 is home


def test_mavproxy_session_params_missions_modes_guided(tmp_path: Path) -> None:
    obs = gcs("udpin:127.0.0.1:0")  # the UDP ground station: binds first, the SITL sends to it
    udp_port = obs.port.getsockname()[1]
    sitl = SitlProcess(tmp_path / "state", speed=6.0, udp_port=udp_port)
    mp = None
    tcp2 = None
    try:
        sitl.out.expect(r"new state: origin", 30)
        mp = MavProxy(sitl.url, tmp_path)
        tcp2 = gcs(sitl.url, sysid=251)  # a second TCP ground station beside MAVProxy and the navigation feed
        assert tcp2.wait_heartbeat(timeout=10) is not None
        assert wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1) is not None
        mp.out.expect(r"Mode POSHOLD", 30)  # MAVProxy names the boot mode (custom_mode 16)
        mp.out.expect(r"Received (\d+) parameters", 60)

        # INT32 and UINT8 parameters, set the MAVProxy way (PARAM_SET with REAL32)
        mp.cmd("param set MAN_TMO 3")          # REAL32
        mp.cmd("param set TRAJ_SOURCE 1")      # INT32
        mp.cmd("param set MPC_USE_CUR 0")      # UINT8
        mp.cmd("param set MIS_SPEED 1.0")
        for name, value, ptype in (("TRAJ_SOURCE", 1, 6), ("MPC_USE_CUR", 0, 1), ("MIS_SPEED", 1.0, 9)):
            def ok(m, name=name, value=value):
                return m.param_id == name and m.param_value == value
            tcp2.mav.param_request_read_send(1, 1, name.encode(), -1)
            got = wait_msg(tcp2, "PARAM_VALUE", cond=ok, timeout=20)
            assert got.param_type == ptype  # echoed in the parameter's own type

        # a local-frame WPL file, read back unchanged (MIS_LOC_SCALE 7: MAVProxy's scaling)
        local = [(4.0, 5.0, 1.0), (4.0, 9.0, 1.5), (6.0, 11.0, 1.0)]
        _wpl(tmp_path / "local.txt", 1, local)
        mp.cmd(f"wp load {tmp_path / 'local.txt'}")
        mp.out.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", 30)
        assert _listed(mp, 3) == [(1.0, x, y, z) for x, y, z in local]

        mp.cmd("arm throttle")
        wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.base_mode & 128)
        _fly_mission(mp, obs, 3, "local mission")

        # a global-frame WPL file (frame 3: altitude above home; negative is depth)
        lat0, lon0, _ = ORIGIN
        dlon = 1.0 / (M_PER_DEG * math.cos(math.radians(lat0)))
        # (north, east) = (9, 12) then (11, 9): turns of at most 80 degrees (this vehicle, with
        # the time-parameterized legs of today's trajectory module, swings wide on sharp turns)
        glob = [(lat0 + 9.0 / M_PER_DEG, lon0 + 12.0 * dlon, -1.0), (lat0 + 11.0 / M_PER_DEG, lon0 + 9.0 * dlon, -0.5)]
        _wpl(tmp_path / "global.txt", 3, glob)
        mp.cmd(f"wp load {tmp_path / 'global.txt'}")
        mp.out.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", 30)
        listed = _listed(mp, 2)
        assert [f for f, *_ in listed] == [3.0, 3.0]
        for (_, x, y, z), (lat, lon, alt) in zip(listed, glob):
            assert round(x * 1e7) == int(lat * 1e7) and round(y * 1e7) == int(lon * 1e7) and z == alt
        # replacing the mission held the vehicle (POSHOLD); fly the new one
        wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 16)
        _fly_mission(mp, obs, 2, "global mission")
        gp = wait_msg(obs, "GLOBAL_POSITION_INT")
        assert abs(gp.lat * 1e-7 - glob[-1][0]) * M_PER_DEG < 1.5
        assert abs(gp.relative_alt * 1e-3 - glob[-1][2]) < 1.5

        # guided goto by name and by MAVProxy's own command, reached within a bound
        mp.cmd("mode GUIDED")
        wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 4)
        tgt = (lat0 + 13.0 / M_PER_DEG, lon0 + 6.0 * dlon, -2.0)  # (north, east, down) = (13, 6, 2)
        mp.cmd(f"guided {tgt[0]:.8f} {tgt[1]:.8f} {tgt[2]}")
        wait_msg(obs, "STATUSTEXT", cond=lambda m: "guided: target reached" in m.text, timeout=60)
        pos = wait_msg(obs, "LOCAL_POSITION_NED")
        assert math.hypot(pos.x - 13.0, pos.y - 6.0) < 1.5 and abs(pos.z - 2.0) < 1.5

        mp.cmd("mode POSHOLD")
        hb = wait_msg(obs, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 16)
        assert mavutil.mode_string_v10(hb) == "POSHOLD"
        # The navigation feed was never evicted by the ground stations: no failsafe.
        texts = "".join(sitl.out.seen)
        assert "failsafe" not in texts
        assert sitl.proc.poll() is None
    finally:
        if mp is not None:
            mp.close()
        if tcp2 is not None:
            tcp2.close()
        obs.close()
        rc = sitl.stop()
    assert rc == 0
    # the mission survives a restart of the SITL (storage in the state folder)
    again = SitlProcess(tmp_path / "state", speed=1.0)
    try:
        c = gcs(again.url)
        assert c.wait_heartbeat(timeout=10) is not None
        c.mav.mission_request_list_send(1, 1, 0)
        assert wait_msg(c, "MISSION_COUNT").count == 3  # home and the two items
        c.close()
        assert not re.search(r"new state", "".join(again.out.seen))
    finally:
        assert again.stop() == 0
