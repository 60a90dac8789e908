"""The firmware's SLCAN code (firmware/app/slcan.c) against python-can's
`slcan` interface over a real TCP socket on 127.0.0.1 (channel
socket://127.0.0.1:PORT), both directions; then malformed lines followed by
normal traffic."""

from __future__ import annotations

import os
import queue
import re
import socket
import sys
import threading

import can
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "app"))
from can_ffi import load

lib, ffi = load()
OK = lib.AUVMPC_OK


class Parser:
    """The C parser fed byte by byte, as the firmware's CAN stream does."""

    def __init__(self, ack_frames: bool = False):
        self.s = ffi.new("auvmpc_slcan_t *")
        assert lib.auvmpc_slcan_init(self.s, ack_frames) == OK
        self.frame = ffi.new("auvmpc_can_frame_t *")
        self.reply = ffi.new("uint8_t[8]")
        self.reply_len = ffi.new("size_t *")
        self.event = ffi.new("auvmpc_slcan_event_t *")

    def feed(self, data: bytes):
        """Events completed by data: list of (event name, frame or None, reply bytes)."""
        out = []
        for b in data:
            assert lib.auvmpc_slcan_feed(self.s, b, self.frame, self.reply, self.reply_len, self.event) == OK
            ev = ffi.string(lib.auvmpc_slcan_event_str(self.event[0])).decode()
            reply = bytes(ffi.buffer(self.reply, self.reply_len[0]))
            if ev != "none" or reply:
                frame = None
                if ev == "frame":
                    frame = (self.frame.id, bytes(ffi.buffer(self.frame.data, self.frame.len)))
                out.append((ev, frame, reply))
        return out

    def stats(self) -> dict:
        st_ = self.s.stats
        return {k: getattr(st_, k) for k in dir(st_)}


def c_format(can_id: int, data: bytes) -> bytes:
    f = ffi.new("auvmpc_can_frame_t *")
    f.id = can_id
    f.len = len(data)
    for i, b in enumerate(data):
        f.data[i] = b
    buf = ffi.new("uint8_t[27]")
    n = lib.auvmpc_slcan_format(f, buf, 27)
    return bytes(ffi.buffer(buf, n))


class Adapter(threading.Thread):
    """The firmware's side of the link: a TCP server whose bytes go through
    the C parser; answers go back, frames land in a queue; raw bytes are
    recorded so that python-can's encoding can be compared with ours."""

    def __init__(self, listener: socket.socket):
        super().__init__(daemon=True)
        self.listener = listener
        self.parser = Parser()
        self.frames: queue.Queue = queue.Queue()
        self.raw = bytearray()
        self.lock = threading.Lock()
        self.conn: socket.socket | None = None
        self.ready = threading.Event()
        self.stop = False

    def run(self):
        self.conn, _ = self.listener.accept()
        self.conn.settimeout(0.05)
        self.ready.set()
        while not self.stop:
            try:
                data = self.conn.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            with self.lock:
                self.raw.extend(data)
                for ev, frame, reply in self.parser.feed(data):
                    if reply:
                        self.conn.sendall(reply)
                    if frame is not None:
                        self.frames.put(frame)

    def send(self, line: bytes):
        with self.lock:
            self.conn.sendall(line)


@pytest.fixture(scope="module")
def link():
    listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    port = listener.getsockname()[1]
    adapter = Adapter(listener)
    adapter.start()
    bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", bitrate=500000, sleep_after_open=0)
    assert adapter.ready.wait(5.0)
    yield bus, adapter
    bus.shutdown()
    adapter.stop = True
    adapter.join(2.0)
    listener.close()


def wait_frame(adapter: Adapter):
    return adapter.frames.get(timeout=5.0)


def test_python_can_opens_the_channel(link):
    bus, adapter = link
    # python-can sends C, S6, an empty line, O (set_bitrate) and O again (open)
    msg = can.Message(arbitration_id=0x1004060A, is_extended_id=True, data=b"\x01\x02")
    bus.send(msg)
    assert wait_frame(adapter) == (0x1004060A, b"\x01\x02")
    s = adapter.parser.s
    assert s.open and not s.listen_only and s.bitrate_index == 6
    assert s.stats.commands >= 3 and s.stats.malformed == 0 and s.stats.rejected == 0


def test_version_and_serial_number_answers(link):
    bus, _ = link
    assert bus.get_version(timeout=2.0) == (1, 0)
    assert bus.get_serial_number(timeout=2.0) == "AUV1"


extended_frames = st.tuples(st.integers(0, 0x1FFFFFFF), st.binary(max_size=8))


@settings(max_examples=120, deadline=None)
@given(frame=extended_frames)
def test_python_can_to_c(link, frame):
    bus, adapter = link
    can_id, data = frame
    with adapter.lock:
        adapter.raw.clear()
    bus.send(can.Message(arbitration_id=can_id, is_extended_id=True, data=data))
    assert wait_frame(adapter) == (can_id, data)
    # python-can's line and ours are byte-identical
    with adapter.lock:
        assert bytes(adapter.raw) == c_format(can_id, data)


@settings(max_examples=120, deadline=None)
@given(frame=extended_frames)
def test_c_to_python_can(link, frame):
    bus, adapter = link
    can_id, data = frame
    adapter.send(c_format(can_id, data))
    msg = bus.recv(timeout=5.0)
    while msg is not None and msg.arbitration_id != can_id:  # pragma: no cover - stale frames
        msg = bus.recv(timeout=5.0)
    assert msg is not None
    assert msg.is_extended_id and not msg.is_remote_frame
    assert (msg.arbitration_id, bytes(msg.data), msg.dlc) == (can_id, data, len(data))


def test_standard_frames_from_python_can_are_rejected_and_counted(link):
    bus, adapter = link
    before = adapter.parser.s.stats.rejected_std
    bus.send(can.Message(arbitration_id=0x123, is_extended_id=False, data=b"\xaa"))
    bus.send(can.Message(arbitration_id=0x1ABCDE, is_extended_id=True, data=b"\xbb"))
    assert wait_frame(adapter) == (0x1ABCDE, b"\xbb")  # the next good frame still passes
    assert adapter.parser.s.stats.rejected_std == before + 1


# ------------------------------------------------------------ bad input


def test_malformed_lines_then_normal_traffic():
    p = Parser()
    assert [e for e, _, _ in p.feed(b"O\r")] == ["command"]
    bad = [
        b"T123\r",                      # too short
        b"T1234567G0\r",                # non-hex id
        b"T12345678911\r",              # dlc 9
        b"T123456782AA\r",              # fewer data bytes than dlc
        b"T123456781AABB\r",            # more data bytes than dlc
        b"T200000000\r",                # id above 29 bits
        b"T12345678" + b"F" * 40 + b"\r",  # over-long line
        b"T1234\x00678\r",              # binary in a line
        b"S\r", b"s12\r", b"Ox\r", b"Z5\r", b"M123\r",
    ]
    for line in bad:
        events = p.feed(line)
        assert events == [("malformed", None, b"\a")], line
    stats = p.stats()
    assert stats["malformed"] == len(bad) and stats["overflow"] == 1 and stats["frames"] == 0
    # rejected but well formed
    for line in (b"t1238AABBCCDDEEFF0011\r", b"r1230\r", b"R123456780\r", b"D1234567800\r", b"X\r"):
        assert [e for e, _, r in p.feed(line)] == ["rejected"], line
    assert p.stats()["rejected_std"] == 1 and p.stats()["rejected"] == 4
    # normal traffic goes on, also after CR LF and empty lines
    events = p.feed(b"\r\n\rT1FFFFFFF8" + b"0102030405060708" + b"\r\n" + b"T000000000\r")
    assert [(e, f) for e, f, _ in events] == [
        ("frame", (0x1FFFFFFF, bytes(range(1, 9)))), ("frame", (0, b""))]


def test_frames_while_closed_or_listen_only_are_refused():
    p = Parser(ack_frames=True)
    assert p.feed(b"T000000010\r") == [("rejected", None, b"\a")]
    assert p.feed(b"L\r") == [("command", None, b"\r")]
    assert p.feed(b"T000000010\r") == [("rejected", None, b"\a")]
    assert p.stats()["closed"] == 2
    p.feed(b"C\rO\r")
    assert p.feed(b"T000000010\r") == [("frame", (1, b""), b"Z\r")]
    p.feed(b"C\r")
    assert not p.s.open


@settings(max_examples=200, deadline=None)
@given(garbage=st.binary(max_size=120))
def test_any_garbage_then_a_good_frame(garbage):
    # Garbage that happens to hold the close or listen-only command ("C", "L" as a whole
    # line) legitimately stops frames from being taken: that is the state machine, not garbage.
    assume(not {b"C", b"L"} & set(re.split(rb"[\r\n]", garbage + b"\r")))
    p = Parser()
    p.feed(b"O\r")
    events = p.feed(garbage + b"\rT0ABCDEF12" + b"BEEF\r")
    assert events[-1][:2] == ("frame", (0x0ABCDEF1, b"\xbe\xef"))
    s = p.stats()
    assert s["lines"] >= 1 and p.s.len == 0


def test_format_bad_input():
    f = ffi.new("auvmpc_can_frame_t *")
    buf = ffi.new("uint8_t[27]")
    f.id = 0x20000000
    assert lib.auvmpc_slcan_format(f, buf, 27) == 0
    f.id = 1
    f.len = 9
    assert lib.auvmpc_slcan_format(f, buf, 27) == 0
    f.len = 8
    assert lib.auvmpc_slcan_format(f, buf, 26) == 0
    assert lib.auvmpc_slcan_format(f, buf, 27) == 27
    assert lib.auvmpc_slcan_format(ffi.NULL, buf, 27) == 0


def test_feed_bad_arguments():
    s = ffi.new("auvmpc_slcan_t *")
    frame = ffi.new("auvmpc_can_frame_t *")
    reply = ffi.new("uint8_t[8]")
    n = ffi.new("size_t *")
    ev = ffi.new("auvmpc_slcan_event_t *")
    assert lib.auvmpc_slcan_feed(s, ord("O"), frame, reply, n, ev) == lib.AUVMPC_ERR_STATE
    assert lib.auvmpc_slcan_init(s, False) == OK
    assert lib.auvmpc_slcan_feed(s, ord("O"), ffi.NULL, reply, n, ev) == lib.AUVMPC_ERR_NULL
    assert lib.auvmpc_slcan_init(ffi.NULL, False) == lib.AUVMPC_ERR_NULL


# ------------------------------------------- the whole chain, as in HIL


def test_dronecan_over_python_can_both_ways(link):
    """What hil_sim and the firmware do: esc.Status frames built by `dronecan`
    go out through python-can and arrive through the C SLCAN parser in the C
    DroneCAN receiver; a RawCommand published by the C code goes out through
    the C SLCAN formatter and is decoded by `dronecan` from python-can."""
    import dronecan
    from dronecan import transport

    bus, adapter = link
    status_type = dronecan.uavcan.equipment.esc.Status
    rx = ffi.new("auvmpc_dc_rx_t *")
    assert lib.auvmpc_dc_rx_init(rx, 10) == OK
    assert lib.auvmpc_dc_rx_subscribe(rx, 1034, False, status_type.get_data_type_signature(), 14) == OK
    out = ffi.new("auvmpc_dc_transfer_t *")
    outcome = ffi.new("auvmpc_dc_rx_outcome_t *")
    decoded = ffi.new("auvmpc_dc_esc_status_t *")
    for esc in range(8):
        msg = status_type(error_count=0, voltage=16.0, current=1.5 + esc, temperature=300.0,
                          rpm=100 * esc - 350, power_rating_pct=10, esc_index=esc)
        t = transport.Transfer(transfer_id=esc, source_node_id=20 + esc, payload=msg, transfer_priority=16)
        for f in t.to_frames():
            bus.send(can.Message(arbitration_id=f.message_id, is_extended_id=True, data=bytes(f.bytes)))
        for _ in t.to_frames():
            can_id, data = wait_frame(adapter)
            frame = ffi.new("auvmpc_can_frame_t *", {"id": can_id, "len": len(data), "data": list(data)})
            assert lib.auvmpc_dc_rx_accept(rx, frame, 0, out, outcome) == OK
        assert outcome[0] == lib.AUVMPC_DC_RX_TRANSFER
        assert lib.auvmpc_dc_esc_status_decode(out.payload, out.len, decoded) == OK
        assert (decoded.esc_index, decoded.rpm, decoded.current) == (esc, 100 * esc - 350, 1.5 + esc)
        assert out.id.source_node == 20 + esc
    assert rx.stats.transfers == 8 and rx.stats.frames == 24

    tx = ffi.new("auvmpc_dc_tx_t *")
    assert lib.auvmpc_dc_tx_init(tx, 10) == OK
    cmds = [0, 300, -300, 8191, -8192, 1234, -4321, 77]
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_publish_raw_command(tx, ffi.new("int16_t[]", cmds), 8, 8, frames, n) == OK
    for i in range(n[0]):
        adapter.send(c_format(frames[i].id, bytes(ffi.buffer(frames[i].data, frames[i].len))))
    manager = transport.TransferManager()
    result = None
    while result is None:
        msg = bus.recv(timeout=5.0)
        assert msg is not None
        result = manager.receive_frame(transport.Frame(msg.arbitration_id, msg.data))
    t = transport.Transfer()
    t.from_frames(result)
    assert list(t.payload.cmd) == cmds and t.source_node_id == 10 and t.transfer_priority == 8
