"""Missions as MAVLink specifies them, flown in the SITL (lockstep, ODOMETRY
time) by a pymavlink ground station on the ArduSub face:

- AUTO with one waypoint 8 m behind the vehicle: the leg turns while it
  translates (the direct path), within 1.5 m in a bounded simulated time;
- a survey: waypoint yaws (param4, degrees) held at each waypoint, not only
  the last; NAV_LOITER_TIME held at its position for param1 s; NAV_DELAY
  waiting param1 s; NAV_LOITER_UNLIM held until the next mode command;
  MISSION_ITEM_REACHED and MISSION_CURRENT in ArduPilot's order.

The measures are printed (pytest -s) and written in docs/sitl.md.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sitl_harness import SitlProcess, gcs, mavutil, wait_msg

mav = mavutil.mavlink
M_PER_DEG = 111319.49079327357  # the firmware's flat earth (WGS-84 equatorial metres per degree)
SPEED = 6.0  # the SITL's speed-up
REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def _cmd(conn: Any, command: int, *p: float) -> Any:
    params = list(p) + [0.0] * (7 - len(p))
    conn.mav.command_long_send(1, 1, command, 0, *params)
    return wait_msg(conn, "COMMAND_ACK", cond=lambda m: m.command == command)


def _fw(kind: str, cond=lambda m: True, timeout: float = 20.0) -> Any:
    return lambda conn: wait_msg(conn, kind, cond=lambda m: m.get_srcSystem() == 1 and cond(m), timeout=timeout)


def _upload(conn: Any, items: list[tuple], texts: list[str] | None = None) -> Any:
    """The mission protocol; the firmware's STATUSTEXTs meanwhile appended to texts."""
    conn.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        m = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "STATUSTEXT"])
        if m.get_type() == "STATUSTEXT":
            if texts is not None:
                texts.append(m.text)
            continue
        if m.get_type() == "MISSION_ACK":
            return m
        frame, cmd, p1, p2, p3, p4, x, y, z = items[m.seq]
        conn.mav.mission_item_int_send(1, 1, m.seq, frame, cmd, 0, 1, p1, p2, p3, p4, x, y, z, 0)


class Watch:
    """Every message of the firmware as it comes, with the simulated clock
    (AUVMPC_MPC_STATUS), the pose (LOCAL_POSITION_NED, ATTITUDE) and the
    mission events (time, kind, seq) seen so far."""

    def __init__(self, conn: Any):
        self.conn = conn
        self.t = 0.0
        self.x = self.y = self.z = self.yaw = self.speed = math.nan
        self.events: list[tuple[float, str, int]] = []
        self.reached_yaw: dict[int, float] = {}

    def step(self) -> Any:
        m = self.conn.recv_match(blocking=True, timeout=0.2)
        if m is None or m.get_srcSystem() != 1:
            return None
        k = m.get_type()
        if k == "AUVMPC_MPC_STATUS":
            self.t = m.time_usec * 1e-6
        elif k == "LOCAL_POSITION_NED":
            self.x, self.y, self.z = m.x, m.y, m.z
            self.speed = math.hypot(m.vx, m.vy)
        elif k == "ATTITUDE":
            self.yaw = m.yaw
        elif k in ("MISSION_ITEM_REACHED", "MISSION_CURRENT"):
            self.events.append((self.t, k, m.seq))
            if k == "MISSION_ITEM_REACHED":
                self.reached_yaw[m.seq] = self.yaw
        return m

    def until(self, cond, sim_timeout: float, what: str) -> None:
        """Until cond(self) holds, at most sim_timeout simulated seconds."""
        self.step()
        while math.isnan(self.x) or self.t == 0.0:
            self.step()
        t_end = self.t + sim_timeout
        while not cond(self):
            assert self.t < t_end, f"{what}: not within {sim_timeout:g} s (sim); events {self.events[-8:]}"
            self.step()

    def reached(self, seq: int) -> float | None:
        return next((t for t, k, s in self.events if k == "MISSION_ITEM_REACHED" and s == seq), None)


def _start(tmp_path: Path) -> tuple[SitlProcess, Any, Watch, Any]:
    sitl = SitlProcess(tmp_path / "state", speed=SPEED)
    conn = gcs(sitl.url)
    w = Watch(conn)
    _fw("HEARTBEAT")(conn)
    assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4).result == 0  # GUIDED
    assert _cmd(conn, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == 0
    home = _fw("HOME_POSITION")(conn)
    return sitl, conn, w, home


def _offset(gp: Any, north: float, east: float) -> tuple[int, int]:
    lat = gp.lat + round(north / M_PER_DEG * 1e7)
    lon = gp.lon + round(east / (M_PER_DEG * math.cos(math.radians(gp.lat * 1e-7))) * 1e7)
    return lat, lon


def _home_item(home: Any) -> tuple:
    return (mav.MAV_FRAME_GLOBAL, 16, 0, 0, 0, 0, home.latitude, home.longitude, home.altitude * 1e-3)


def test_auto_leg_behind_the_vehicle_turns_while_it_translates(tmp_path: Path) -> None:
    sitl, conn, w, home = _start(tmp_path)
    try:
        att = _fw("ATTITUDE")(conn)
        gp = _fw("GLOBAL_POSITION_INT")(conn)
        here = _fw("LOCAL_POSITION_NED")(conn)
        north, east = -8.0 * math.cos(att.yaw), -8.0 * math.sin(att.yaw)
        target = (here.x + north, here.y + east)
        lat, lon = _offset(gp, north, east)
        items = [_home_item(home), (REL, 16, 0, 0, 0, math.nan, lat, lon, -here.z)]
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        w.until(lambda s: s.t > 0, 10.0, "a control step")
        t0 = w.t
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        w.until(lambda s: math.hypot(s.x - target[0], s.y - target[1]) < 1.5, 120.0, "within 1.5 m of the waypoint")
        t_auto = w.t - t0
        # measured 15.5 s (sim) with the direct leg; 142.5 s with the planned path's turn in place first
        assert t_auto < 32.0, t_auto
        w.until(lambda s: s.reached(1) is not None, 60.0, "MISSION_ITEM_REACHED 1")
        print(f"\nAUTO leg 8 m behind: within 1.5 m in {t_auto:.1f} s (sim)")
    finally:
        conn.close()
        rc = sitl.stop()
    assert rc == 0


def test_survey_yaws_loiters_and_delay(tmp_path: Path) -> None:
    sitl, conn, w, home = _start(tmp_path)
    try:
        gp = _fw("GLOBAL_POSITION_INT")(conn)
        here = _fw("LOCAL_POSITION_NED")(conn)
        att = _fw("ATTITUDE")(conn)
        depth = -here.z
        p = {k: _offset(gp, n, e) for k, (n, e) in {"a": (5.0, 0.0), "b": (5.0, 4.0), "c": (0.0, 4.0)}.items()}
        loiter_s, delay_s = 5.0, 4.0
        items = [_home_item(home),
                 (REL, 16, 0, 0, 0, 90.0, *p["a"], depth),               # 1: yaw east at a (intermediate)
                 (REL, 16, 0, 0, 0, 180.0, *p["b"], depth),              # 2: yaw south at b
                 (REL, 19, loiter_s, 0, 0, 0, *p["b"], depth),           # 3: LOITER_TIME at b
                 (mav.MAV_FRAME_MISSION, 93, delay_s, -1, -1, -1, 0, 0, 0),  # 4: NAV_DELAY
                 (REL, 16, 0, 0, 0, -90.0, *p["c"], depth),              # 5: yaw west at c
                 (REL, 17, 0, 0, 0, 0.0, *p["c"], depth)]                # 6: LOITER_UNLIM at c, yaw north
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        # read back as sent: the commands and their times
        conn.mav.mission_request_list_send(1, 1, 0)
        assert wait_msg(conn, "MISSION_COUNT").count == len(items)
        for seq in (3, 4, 6):
            conn.mav.mission_request_int_send(1, 1, seq, 0)
            back = wait_msg(conn, "MISSION_ITEM_INT", cond=lambda m, s=seq: m.seq == s)
            assert back.command == items[seq][1] and back.param1 == items[seq][2], back
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        w.until(lambda s: s.reached(5) is not None, 240.0, "waypoint c")
        w.until(lambda s: any(e[1] == "MISSION_CURRENT" and e[2] == 6 for e in s.events), 10.0, "current 6")
        # each waypoint's yaw where it was reached (the MPC's pose, ATTITUDE just before)
        for seq, yaw_deg in ((1, 90.0), (2, 180.0), (5, -90.0)):
            assert w.reached(seq) is not None, seq
            err = math.remainder(w.reached_yaw[seq] - math.radians(yaw_deg), 2 * math.pi)
            assert abs(err) < 0.2, (seq, math.degrees(w.reached_yaw[seq]))
        reached = [s for _, k, s in w.events if k == "MISSION_ITEM_REACHED"]
        assert reached == [1, 2, 3, 4, 5], w.events
        # ArduPilot's order: each REACHED k is followed by MISSION_CURRENT k + 1 (the next one said)
        for k in range(1, 6):
            i = w.events.index(next(e for e in w.events if e[1] == "MISSION_ITEM_REACHED" and e[2] == k))
            nxt = next(e for e in w.events[i + 1:] if e[1] == "MISSION_CURRENT")
            assert nxt[2] == k + 1, (k, nxt)
        # the loiter at b's position (already there): REACHED 3 loiter_s after REACHED 2
        dt_loiter = w.reached(3) - w.reached(2)
        assert loiter_s - 0.3 <= dt_loiter <= loiter_s + 1.5, dt_loiter
        dt_delay = w.reached(4) - w.reached(3)
        assert delay_s - 0.01 <= dt_delay <= delay_s + 0.3, dt_delay  # counted from REACHED 3
        # the unlimited loiter: reached c, turned north, held there with no REACHED 6 for 8 s (sim)
        w.until(lambda s: abs(math.remainder(s.yaw, 2 * math.pi)) < 0.1, 60.0, "north at c")
        t_held = w.t
        c_local = (here.x + 0.0, here.y + 4.0)
        while w.t < t_held + 8.0:
            w.step()
            assert math.hypot(w.x - c_local[0], w.y - c_local[1]) < 1.0, (w.x, w.y)
        assert w.reached(6) is None
        assert _cmd(conn, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 16).result == 0
        _fw("HEARTBEAT", lambda m: m.custom_mode == 16)(conn)
        print(f"\nsurvey: loiter {loiter_s:g} s held {dt_loiter:.2f} s, delay {delay_s:g} s waited {dt_delay:.2f} s "
              f"(sim); start yaw {math.degrees(att.yaw):.0f} deg")
    finally:
        conn.close()
        rc = sitl.stop()
    assert rc == 0


def test_waypoint_hold_acceptance_and_pass_radius(tmp_path: Path) -> None:
    """NAV_WAYPOINT as MAVLink specifies it: param1 the hold (s) at the waypoint once
    reached, param2 the acceptance radius (0: MIS_ACC_RAD, 1 m), param3 the pass
    radius: 0 passes through; negative (a counter-clockwise pass) and one with a hold are refused
    with the item and the reason named, and a positive one is read back as sent."""
    sitl, conn, w, home = _start(tmp_path)
    try:
        gp = _fw("GLOBAL_POSITION_INT")(conn)
        here = _fw("LOCAL_POSITION_NED")(conn)
        depth = -here.z
        pts = {"a": (5.0, 0.0), "b": (5.0, 5.0), "c": (0.0, 5.0)}
        p = {k: _offset(gp, n, e) for k, (n, e) in pts.items()}
        loc = {k: (here.x + n, here.y + e) for k, (n, e) in pts.items()}
        hold_s, radius = 4.0, 3.0
        # a pass radius that cannot be flown: refused, the item and the reason said
        for p1, p3 in ((0, -2.0), (0, 1001.0), (3.0, 2.0)):  # counter-clockwise, too far, with a hold
            bad = [_home_item(home), (REL, 16, 0, 0, 0, math.nan, *p["a"], depth),
                   (REL, 16, p1, 0, p3, math.nan, *p["b"], depth)]
            texts: list[str] = []
            assert _upload(conn, bad, texts).type == mav.MAV_MISSION_INVALID_PARAM3
            assert "mission item 2: pass radius <0, >1000 m or held" in texts, texts
        # a positive one is kept (flown: test_core_path_corner_joined_and_pass_radius) and read back
        assert _upload(conn, [_home_item(home), (REL, 16, 0, 0, 2.5, math.nan, *p["a"], depth)]).type == \
            mav.MAV_MISSION_ACCEPTED
        conn.mav.mission_request_int_send(1, 1, 1, 0)
        back = wait_msg(conn, "MISSION_ITEM_INT", cond=lambda m: m.seq == 1)
        assert (back.param2, back.param3) == (0.0, 2.5), back
        # a hold over its range: refused as param1
        assert _upload(conn, [_home_item(home), (REL, 16, -1.0, 0, 0, math.nan, *p["a"], depth)]).type == \
            mav.MAV_MISSION_INVALID_PARAM1
        items = [_home_item(home),
                 (REL, 16, hold_s, 0, 0, math.nan, *p["a"], depth),   # 1: hold 4 s at a
                 (REL, 16, 0, radius, 0, math.nan, *p["b"], depth),   # 2: reached within 3 m of b
                 # 3: a delay of 0 s, so that 2 is where its line ends (a corner joined into the next
                 # line is reached when the reference turns it: the radius is then its rounding's)
                 (mav.MAV_FRAME_MISSION, 93, 0.0, -1, -1, -1, 0, 0, 0),
                 (REL, 16, 0, 0, 0, math.nan, *p["c"], depth),        # 4: MIS_ACC_RAD (1 m)
                 (REL, 19, 2000.0, 0, 0, 0, *p["c"], depth)]          # 5: a long loiter (time > 1000 s)
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        for seq, p1, p2 in ((1, hold_s, 0.0), (2, 0.0, radius), (5, 2000.0, 0.0)):
            conn.mav.mission_request_int_send(1, 1, seq, 0)
            back = wait_msg(conn, "MISSION_ITEM_INT", cond=lambda m, s=seq: m.seq == s)
            assert (back.command, back.param1, back.param2) == (items[seq][1], p1, p2), back
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        dist = lambda s, k: math.hypot(s.x - loc[k][0], s.y - loc[k][1])
        w.until(lambda s: dist(s, "a") < 1.0, 120.0, "within 1 m of a")
        t_at_a = w.t
        far = 0.0
        while w.reached(1) is None:
            assert w.t < t_at_a + hold_s + 20.0, ("REACHED 1 late", w.events[-6:])
            w.step()
            if w.reached(1) is None:
                far = max(far, dist(w, "a"))
        t_held = w.reached(1) - t_at_a
        # from the first LOCAL_POSITION_NED within 1 m (telemetry is sampled: up to 1 s of simulated
        # time late at this speed-up); no hold would give REACHED at once
        assert hold_s - 1.0 <= t_held <= hold_s + 8.0, t_held
        assert far < 1.5, far  # stayed at a while it held
        w.until(lambda s: s.reached(2) is not None, 120.0, "REACHED 2")
        d_b = dist(w, "b")
        assert 1.3 < d_b < radius + 0.4, d_b  # the item's radius, not MIS_ACC_RAD's 1 m
        w.until(lambda s: s.reached(4) is not None, 120.0, "REACHED 4")
        assert dist(w, "c") < 1.4
        print(f"\nwaypoint hold {hold_s:g} s held {t_held:.2f} s (within {far:.2f} m); "
              f"radius {radius:g} m reached at {d_b:.2f} m")
    finally:
        conn.close()
        rc = sitl.stop()
    assert rc == 0


def test_sharp_corners_joined_without_a_stop(tmp_path: Path) -> None:
    """A zigzag of 90-degree corners (each flown as a direct line, turning while it
    translates): consecutive lines join at each corner at the corner speed
    (trajectory.h: the velocity step taken up at MIS_ACCEL within the acceptance
    radius), so the vehicle never comes to rest between the first and the last corner."""
    sitl, conn, w, home = _start(tmp_path)
    try:
        gp = _fw("GLOBAL_POSITION_INT")(conn)
        here = _fw("LOCAL_POSITION_NED")(conn)
        depth = -here.z
        pts = [(6.0, 0.0), (6.0, 6.0), (12.0, 6.0), (12.0, 12.0), (18.0, 12.0)]
        items = [_home_item(home)] + [(REL, 16, 0, 0, 0, math.nan, *_offset(gp, n, e), depth) for n, e in pts]
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        w.until(lambda s: s.t > 0, 10.0, "a control step")
        t0 = w.t
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        w.until(lambda s: s.reached(1) is not None, 180.0, "REACHED 1")
        slowest = math.inf
        while w.reached(4) is None:  # through corners 2, 3 and 4
            assert w.t < t0 + 300.0, ("the zigzag not flown", w.events[-6:])
            w.step()
            slowest = min(slowest, w.speed)
        w.until(lambda s: s.reached(5) is not None, 120.0, "REACHED 5")
        t_flown = w.t - t0
        reached = [s for _, k, s in w.events if k == "MISSION_ITEM_REACHED"]
        assert reached == [1, 2, 3, 4, 5], w.events
        # ending each line at rest (replanned from the pose at zero speed) dips to about 0 m/s at each corner
        assert slowest > 0.12, slowest
        print(f"\nzigzag (4 corners of 90 deg, 30 m, 0.5 m/s): flown in {t_flown:.1f} s (sim), "
              f"slowest {slowest:.2f} m/s between REACHED 1 and 4")
    finally:
        conn.close()
        rc = sitl.stop()
    assert rc == 0


def test_core_path_corner_joined_and_pass_radius(tmp_path: Path) -> None:
    """A mission whose first part is straight on (the core's smooth path would fly it, ending at
    rest) into a sharp corner: the part is flown on joined direct lines, so neither the reference
    nor the vehicle stops at that corner; the next corner has a pass radius (NAV_WAYPOINT param3,
    3 m, MAVLink's clockwise pass by the waypoint at that distance): the vehicle passes it at
    about 3 m with the waypoint on its right (inside this left turn), through the point the
    firmware moves the waypoint to, and its reference turns that corner faster (the corner's
    radius is the pass radius)."""
    sitl, conn, w, home = _start(tmp_path)
    try:
        gp = _fw("GLOBAL_POSITION_INT")(conn)
        here = _fw("LOCAL_POSITION_NED")(conn)
        yaw = _fw("ATTITUDE")(conn).yaw
        depth = -here.z
        fwd, right = (math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))
        # ahead 5 m and 10 m (straight on), 90 deg right 6 m (corner at 2), 90 deg left 6 m (corner at 3)
        plan = [(5.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 6.0, 3.0), (16.0, 6.0, 0.0)]
        ne = [(a * fwd[0] + r * right[0], a * fwd[1] + r * right[1]) for a, r, _ in plan]
        items = [_home_item(home)] + [(REL, 16, 0, 0, p3, math.nan, *_offset(gp, n, e), depth)
                                      for (n, e), (_, _, p3) in zip(ne, plan)]
        assert _upload(conn, items).type == mav.MAV_MISSION_ACCEPTED
        loc = [(here.x + n, here.y + e) for n, e in ne]
        # the pass radius's point: 3 m to the left of the mean direction through waypoint 3
        d_in = (loc[2][0] - loc[1][0], loc[2][1] - loc[1][1])
        d_out = (loc[3][0] - loc[2][0], loc[3][1] - loc[2][1])
        dn = d_in[0] / math.hypot(*d_in) + d_out[0] / math.hypot(*d_out)
        de = d_in[1] / math.hypot(*d_in) + d_out[1] / math.hypot(*d_out)
        off = (loc[2][0] + 3.0 * de / math.hypot(dn, de), loc[2][1] - 3.0 * dn / math.hypot(dn, de))
        near_off = math.inf
        # the reference (POSITION_TARGET_LOCAL_NED) more often, to see its speed at the corners
        conn.mav.param_set_send(1, 1, b"TEL_TGT_HZ", 20.0, mav.MAV_PARAM_TYPE_REAL32)
        wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "TEL_TGT_HZ")
        w.until(lambda s: s.t > 0, 10.0, "a control step")
        t0 = w.t
        assert _cmd(conn, mav.MAV_CMD_MISSION_START).result == 0
        w.until(lambda s: s.reached(1) is not None, 120.0, "REACHED 1")
        near = {2: math.inf, 3: math.inf}
        slow = {2: math.inf, 3: math.inf}
        ref: dict[int, list[tuple[float, float, float]]] = {2: [], 3: []}  # (sim time, x, y) near each corner
        dist = lambda x, y, k: math.hypot(x - loc[k - 1][0], y - loc[k - 1][1])  # noqa: E731
        # the corner flown: the waypoint, or the moved point of the pass radius
        flown = lambda x, y, k: dist(x, y, k) if k == 2 else math.hypot(x - off[0], y - off[1])  # noqa: E731
        while w.reached(4) is None:
            assert w.t < t0 + 240.0, ("the mission not flown", w.events[-6:])
            m = w.step()
            for k in (2, 3):
                if m is not None and m.get_type() == "POSITION_TARGET_LOCAL_NED" and flown(m.x, m.y, k) < 1.5:
                    ref[k].append((w.t, m.x, m.y))
                near[k] = min(near[k], dist(w.x, w.y, k))
                if k == 3:
                    near_off = min(near_off, flown(w.x, w.y, 3))
                if flown(w.x, w.y, k) < 3.0:  # the speed within 3 m of the corner flown
                    slow[k] = min(slow[k], w.speed)
        t_flown = w.t - t0

        def ref_slowest(r: list[tuple[float, float, float]]) -> float:
            """The reference's slowest speed over spans of at least 0.5 s (sim)."""
            later = [next((b for b in r[i + 1:] if b[0] - a[0] >= 0.5), None) for i, a in enumerate(r)]
            spans = [(a, b) for a, b in zip(r, later) if b is not None]
            assert len(spans) >= 3, r
            return min(math.hypot(b[1] - a[1], b[2] - a[2]) / (b[0] - a[0]) for a, b in spans)

        v_ref = {k: ref_slowest(ref[k]) for k in (2, 3)}
        print(f"\ncorner after a straight part: reference never below {v_ref[2]:.2f} m/s within 1.5 m of it, "
              f"vehicle never below {slow[2]:.2f} m/s within 3 m, closest {near[2]:.2f} m; corner with a 3 m "
              f"pass radius: reference {v_ref[3]:.2f} m/s, vehicle {slow[3]:.2f} m/s, closest {near[3]:.2f} m "
              f"(to the moved point {near_off:.2f} m); "
              f"flown in {t_flown:.1f} s (sim)")
        reached = [s for _, k, s in w.events if k == "MISSION_ITEM_REACHED"]
        assert reached == [1, 2, 3, 4], w.events
        # no stop at the corner that ended the straight part: its reference turns at the corner speed,
        # sqrt(MIS_ACCEL 0.1 * MIS_ACC_RAD 1) = 0.32 m/s (it came to rest there when that part was the
        # core's path: 0.07 m/s over 0.5 s), and the vehicle stays above the floor
        assert v_ref[2] > 0.2, v_ref
        assert slow[2] > 0.15, slow
        # the pass radius: the vehicle passes the waypoint at about 3 m, through the moved point
        # (inside the turn), in a faster corner (the mission speed, 0.5 m/s: the step taken up within
        # 3 m), not slowed below the floor
        assert 2.4 <= near[3] <= 3.6, (near, near_off)
        assert near_off < 0.6, (near, near_off)
        assert v_ref[3] > 0.4, v_ref  # measured 0.48 (a 1 m corner radius gives 0.32)
        assert slow[3] > 0.15, slow
    finally:
        conn.close()
        rc = sitl.stop()
    assert rc == 0
