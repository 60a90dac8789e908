"""Ground-station slots and parameter lists of the POSIX firmware shared by many stations.

Slots: when the six TCP slots are full, a newcomer replaces the station silent the longest
(silent for 2 s at least), never one that is talking, never the navigation source (the peer
that sent ODOMETRY); else the newcomer is refused. Parameter lists: each client's
PARAM_REQUEST_LIST has its own cursor and goes to its own link only, so a station repeating it
starves nobody. Every wait is for an event with a generous deadline.
"""

from __future__ import annotations

import socket
import time
from pathlib import Path

from fw_harness import NAN21, FirmwareProcess, mavlink

DEADLINE = 10.0
SLOTS = 6


def packer(sysid: int = 255, compid: int = 190):
    return mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)


class Station:
    """A TCP station: raw socket, its own MAVLink packer and decoder."""

    def __init__(self, port: int, sysid: int = 255, compid: int = 190):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=DEADLINE)
        self.sock.setblocking(False)
        self.tx = packer(sysid, compid)
        self.rx = packer()
        self.closed = False
        self.msgs: list = []

    def send(self, msg) -> None:
        self.sock.sendall(msg.pack(self.tx))

    def pump(self) -> list:
        """Whatever arrived (without waiting); closed is set when the firmware closed it."""
        out = []
        while not self.closed:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionError:
                self.closed = True
                break
            if not data:
                self.closed = True
                break
            try:
                out += self.rx.parse_buffer(data) or []
            except mavlink.MAVError:
                pass
        self.msgs += out
        return out

    def close(self) -> None:
        self.sock.close()


def odometry(st: Station, t_us: int) -> None:
    st.send(st.tx.odometry_encode(t_us, 1, 12, 0.0, 5.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                  NAN21, NAN21, 0, 0, 100))


def heartbeat(st: Station) -> None:
    st.send(st.tx.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))


def until(pred, what: str, tick=None, timeout: float = DEADLINE) -> None:
    end = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < end, f"timed out waiting for {what}"
        if tick is not None:
            tick()
        time.sleep(0.02)


def answers(st: Station, name: bytes = b"MPC_TS") -> bool:
    """The station is served: its PARAM_REQUEST_READ is answered."""
    st.msgs.clear()
    st.send(st.tx.param_request_read_encode(1, 1, name, -1))
    end = time.monotonic() + DEADLINE
    while time.monotonic() < end and not st.closed:
        if any(m.get_type() == "PARAM_VALUE" and m.param_id == name.decode() for m in st.pump()):
            return True
        time.sleep(0.02)
    return False


def test_idle_stations_never_cut_the_navigation_feed(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    stations: list[Station] = []
    nav = Station(fw.mavlink_port, sysid=1, compid=197)
    t = [0]

    def feed() -> None:  # the navigation source at 20 Hz, as a SITL's
        t[0] += 50_000
        odometry(nav, t[0])
        nav.pump()

    try:
        until(lambda: any(m.get_type() == "HEARTBEAT" for m in nav.pump()), "the first HEARTBEAT", feed)
        # Six idle stations: more than the free slots, twice over in time (the silent ones are
        # replaced by the later ones, never the feed).
        for _ in range(2 * SLOTS):
            stations.append(Station(fw.mavlink_port))
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                feed()
                time.sleep(0.05)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            feed()
            time.sleep(0.05)
        assert not nav.closed, "the navigation feed was dropped"
        assert answers(nav)
        for s in stations:
            s.pump()
    finally:
        for s in stations:
            s.close()
        nav.close()
        assert fw.stop() == 0
    # the later stations replaced the silent earlier ones (the firmware closed those)
    assert sum(s.closed for s in stations) >= SLOTS


def test_talking_stations_keep_their_slots_and_the_silent_longest_goes(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    st = [Station(fw.mavlink_port) for _ in range(SLOTS)]
    extra: list[Station] = []
    try:
        for s in st:
            assert answers(s)
        # All six talk: a seventh is refused (closed by the firmware), the six keep working.
        newcomer = Station(fw.mavlink_port)
        extra.append(newcomer)

        def talk(skip: Station | None = None) -> None:
            for s in st:
                if s is not skip:
                    heartbeat(s)
                    s.pump()

        until(lambda: newcomer.pump() is not None and newcomer.closed, "the newcomer refused", talk)
        assert all(answers(s) for s in st)
        # st[2] falls silent for 2.5 s while the others talk: the next newcomer takes its slot.
        quiet = st[2]
        end = time.monotonic() + 2.5
        while time.monotonic() < end:
            talk(skip=quiet)
            time.sleep(0.1)
        late = Station(fw.mavlink_port)
        extra.append(late)
        until(lambda: quiet.pump() is not None and quiet.closed, "the silent station replaced",
              lambda: talk(skip=quiet))
        assert answers(late)
        assert all(answers(s) for s in st if s is not quiet)
    finally:
        for s in st + extra:
            s.close()
        assert fw.stop() == 0


def full_list(st: Station, count: int, tick, sysid: int = 255, compid: int = 190) -> set[int]:
    """Indices of the PARAM_VALUEs st receives after one PARAM_REQUEST_LIST (addressed from
    sysid/compid) until it has them all or the deadline passes."""
    got: set[int] = set()
    tx = packer(sysid, compid)
    st.sock.sendall(tx.param_request_list_encode(1, 1).pack(tx))
    end = time.monotonic() + DEADLINE
    while len(got) < count and time.monotonic() < end:
        got |= {m.param_index for m in st.pump() if m.get_type() == "PARAM_VALUE"}
        tick()
        time.sleep(0.005)
    return got


def param_count(st: Station) -> int:
    st.send(st.tx.param_request_read_encode(1, 1, b"MPC_TS", -1))
    end = time.monotonic() + DEADLINE
    while time.monotonic() < end:
        for m in st.pump():
            if m.get_type() == "PARAM_VALUE":
                return int(m.param_count)
        time.sleep(0.02)
    raise AssertionError("no PARAM_VALUE")


def test_a_station_repeating_param_request_list_starves_nobody(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    me = Station(fw.mavlink_port)
    flood = Station(fw.mavlink_port, sysid=250, compid=1)
    try:
        count = param_count(me)

        def flood_tick() -> None:  # PARAM_REQUEST_LIST every tick, its answers read
            flood.send(flood.tx.param_request_list_encode(1, 1))
            flood.pump()

        got = full_list(me, count, flood_tick)
        assert len(got) == count, f"{len(got)} of {count}"
        # The flooder's lists went to the flooder only: this station got its own list once.
        mine = [m for m in me.msgs if m.get_type() == "PARAM_VALUE"]
        assert len(mine) <= count + 2, len(mine)
        assert any(m.get_type() == "PARAM_VALUE" for m in flood.msgs)
    finally:
        me.close()
        flood.close()
        assert fw.stop() == 0


def test_two_clients_on_one_link_have_their_own_cursors(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    st = Station(fw.mavlink_port)
    try:
        count = param_count(st)
        a, b = packer(255, 190), packer(254, 1)
        st.sock.sendall(a.param_request_list_encode(1, 1).pack(a))
        per_index: dict[int, int] = {}
        restarted = False
        end = time.monotonic() + DEADLINE
        while time.monotonic() < end and (len(per_index) < count or min(per_index.values()) < 2):
            for m in st.pump():
                if m.get_type() == "PARAM_VALUE":
                    per_index[m.param_index] = per_index.get(m.param_index, 0) + 1
            if not restarted and len(per_index) >= 20:
                # the second client asks when the first is part-way: the first goes on where it was
                st.sock.sendall(b.param_request_list_encode(1, 1).pack(b))
                restarted = True
            time.sleep(0.005)
        assert len(per_index) == count and min(per_index.values()) == 2, per_index
    finally:
        st.close()
        assert fw.stop() == 0
