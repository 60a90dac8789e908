"""The firmware's DroneCAN code (firmware/app/dronecan.c) against the
`dronecan` Python package: frame ids, tail bytes, CRC, multi-frame transfers
and the three codecs, in hypothesis round trips both ways; then the receiver's
handling of bad frames."""

from __future__ import annotations

import math
import os
import struct
import sys

import dronecan
import pytest
from dronecan import transport
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "app"))
from can_ffi import load

lib, ffi = load()

RAW = dronecan.uavcan.equipment.esc.RawCommand
STATUS = dronecan.uavcan.equipment.esc.Status
NODE_STATUS = dronecan.uavcan.protocol.NodeStatus
OK = lib.AUVMPC_OK

int14 = st.integers(-8192, 8191)
f32 = st.floats(width=32, allow_nan=False)
priority = st.integers(0, 31)
node = st.integers(1, 127)
tid = st.integers(0, 31)
SETTINGS = settings(max_examples=150, deadline=None)


# ----------------------------------------------------------------- helpers


def sig_of(dtype) -> int:
    return dtype.get_data_type_signature()


def ref_transfer(msg, tid_: int, source: int, prio: int) -> transport.Transfer:
    return transport.Transfer(transfer_id=tid_, source_node_id=source, payload=msg, transfer_priority=prio)


def ref_frames(msg, tid_: int, source: int, prio: int) -> list[tuple[int, bytes]]:
    return [(f.message_id, bytes(f.bytes)) for f in ref_transfer(msg, tid_, source, prio).to_frames()]


def ref_decode_frames(frames: list[tuple[int, bytes]]) -> transport.Transfer:
    t = transport.Transfer()
    t.from_frames([transport.Frame(i, d) for i, d in frames])
    return t


def c_frames_list(frames, n) -> list[tuple[int, bytes]]:
    return [(frames[i].id, bytes(ffi.buffer(frames[i].data, frames[i].len))) for i in range(n)]


def c_raw_encode(cmds: list[int]) -> bytes:
    msg = ffi.new("auvmpc_dc_raw_command_t *")
    msg.n = len(cmds)
    for i, c in enumerate(cmds):
        msg.cmd[i] = c
    buf = ffi.new("uint8_t[64]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_raw_command_encode(msg, buf, 64, n) == OK
    return bytes(ffi.buffer(buf, n[0]))


def c_raw_decode(data: bytes):
    msg = ffi.new("auvmpc_dc_raw_command_t *")
    err = lib.auvmpc_dc_raw_command_decode(data, len(data), msg)
    return err, [msg.cmd[i] for i in range(msg.n)]


STATUS_FIELDS = ("error_count", "voltage", "current", "temperature", "rpm", "power_rating_pct", "esc_index")


def c_status_encode(values: dict) -> bytes:
    msg = ffi.new("auvmpc_dc_esc_status_t *")
    for k in STATUS_FIELDS:
        setattr(msg, k, values[k])
    buf = ffi.new("uint8_t[14]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_esc_status_encode(msg, buf, 14, n) == OK
    return bytes(ffi.buffer(buf, n[0]))


def c_status_decode(data: bytes) -> dict:
    msg = ffi.new("auvmpc_dc_esc_status_t *")
    assert lib.auvmpc_dc_esc_status_decode(data, len(data), msg) == OK
    return {k: getattr(msg, k) for k in STATUS_FIELDS}


NODE_FIELDS = ("uptime_sec", "health", "mode", "sub_mode", "vendor_specific_status_code")


def c_node_encode(values: dict) -> bytes:
    msg = ffi.new("auvmpc_dc_node_status_t *")
    for k in NODE_FIELDS:
        setattr(msg, k, values[k])
    buf = ffi.new("uint8_t[7]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_node_status_encode(msg, buf, 7, n) == OK
    return bytes(ffi.buffer(buf, n[0]))


def same_float(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


class Receiver:
    """The C receiver subscribed to the three types, as the firmware uses it."""

    def __init__(self, node_id: int = 100):
        self.rx = ffi.new("auvmpc_dc_rx_t *")
        assert lib.auvmpc_dc_rx_init(self.rx, node_id) == OK
        for dtype, max_len in ((RAW, 35), (STATUS, 14), (NODE_STATUS, 7)):
            assert lib.auvmpc_dc_rx_subscribe(self.rx, dtype.default_dtid, False, sig_of(dtype), max_len) == OK
        self.out = ffi.new("auvmpc_dc_transfer_t *")
        self.outcome = ffi.new("auvmpc_dc_rx_outcome_t *")

    def feed(self, can_id: int, data: bytes, now_us: int = 0) -> str:
        f = ffi.new("auvmpc_can_frame_t *")
        f.id = can_id
        f.len = len(data)
        for i, b in enumerate(data):
            f.data[i] = b
        assert lib.auvmpc_dc_rx_accept(self.rx, f, now_us, self.out, self.outcome) == OK
        return ffi.string(lib.auvmpc_dc_rx_outcome_str(self.outcome[0])).decode()

    def payload(self) -> bytes:
        return bytes(ffi.buffer(self.out.payload, self.out.len))

    def stats(self) -> dict:
        s = self.rx.stats
        return {k: getattr(s, k) for k in dir(s)}


# ------------------------------------------------------------ primitives


def test_crc_and_seeds_match_reference():
    assert lib.auvmpc_dc_crc_add(0xFFFF, b"123456789", 9) == 0x29B1
    for dtype in (RAW, STATUS, NODE_STATUS):
        assert lib.auvmpc_dc_crc_seed(sig_of(dtype)) == dtype.base_crc


@SETTINGS
@given(prio=priority, dtid=st.integers(0, 65535), source=node)
def test_message_id_pack_unpack_matches_reference(prio, dtid, source):
    t = transport.Transfer(transfer_priority=prio, source_node_id=source)
    t.data_type_id = dtid
    ident = ffi.new("auvmpc_dc_id_t *", {"priority": prio, "data_type_id": dtid, "source_node": source})
    can_id = ffi.new("uint32_t *")
    assert lib.auvmpc_dc_id_pack(ident, can_id) == OK
    assert can_id[0] == t.message_id
    back = ffi.new("auvmpc_dc_id_t *")
    assert lib.auvmpc_dc_id_unpack(t.message_id, back) == OK
    assert (back.priority, back.data_type_id, back.source_node, back.service) == (prio, dtid, source, False)


@SETTINGS
@given(prio=priority, dtid=st.integers(0, 255), source=node, dest=node, request=st.booleans())
def test_service_id_matches_reference(prio, dtid, source, dest, request):
    t = transport.Transfer(transfer_priority=prio, source_node_id=source, dest_node_id=dest,
                           service_not_message=True, request_not_response=request)
    t.data_type_id = dtid
    ident = ffi.new("auvmpc_dc_id_t *", {"priority": prio, "service": True, "request": request,
                                         "data_type_id": dtid, "source_node": source, "dest_node": dest})
    can_id = ffi.new("uint32_t *")
    assert lib.auvmpc_dc_id_pack(ident, can_id) == OK
    assert can_id[0] == t.message_id
    back = ffi.new("auvmpc_dc_id_t *")
    assert lib.auvmpc_dc_id_unpack(can_id[0], back) == OK
    assert (back.service, back.request, back.data_type_id, back.dest_node, back.source_node) == (
        True, request, dtid, dest, source)


def test_id_bad_fields_are_errors():
    can_id = ffi.new("uint32_t *")
    for fields in ({"priority": 32, "source_node": 1}, {"source_node": 128},
                   {"service": True, "data_type_id": 256, "source_node": 1, "dest_node": 2},
                   {"service": True, "source_node": 1, "dest_node": 0},
                   {"source_node": 0, "data_type_id": 4}):
        assert lib.auvmpc_dc_id_pack(ffi.new("auvmpc_dc_id_t *", fields), can_id) == lib.AUVMPC_ERR_SETTING
    assert lib.auvmpc_dc_id_unpack(0x20000000, ffi.new("auvmpc_dc_id_t *")) == lib.AUVMPC_ERR_SETTING


@SETTINGS
@given(value=st.one_of(f32, st.just(math.inf), st.just(-math.inf), st.just(math.nan)))
def test_float16_matches_reference(value):
    half = lib.auvmpc_dc_f16_from_float(value)
    # dronecan saturates to the float16 range (DSDL's cast mode), then converts
    ref_value = max(-65504.0, min(65504.0, value)) if not math.isnan(value) else value
    assert half == transport.f16_from_f32(struct.unpack("<f", struct.pack("<f", ref_value))[0])
    assert same_float(lib.auvmpc_dc_float_from_f16(half), transport.f32_from_f16(half))


def test_float16_decode_every_pattern():
    for half in range(0x10000):
        assert same_float(lib.auvmpc_dc_float_from_f16(half), transport.f32_from_f16(half)), hex(half)


# ----------------------------------------------------------- RawCommand


@SETTINGS
@given(cmds=st.lists(int14, max_size=20))
def test_raw_command_encode_matches_reference(cmds):
    ref = ref_transfer(RAW(cmd=cmds), 0, 1, 0).payload or b""
    assert c_raw_encode(cmds) == bytes(ref)
    err, back = c_raw_decode(bytes(ref))
    assert err == OK and back == cmds


@SETTINGS
@given(cmds=st.lists(st.integers(-32768, 32767), max_size=20))
def test_raw_command_saturates_like_reference(cmds):
    ref = ref_transfer(RAW(cmd=cmds), 0, 1, 0).payload or b""
    assert c_raw_encode(cmds) == bytes(ref)


@SETTINGS
@given(data=st.binary(max_size=40))
def test_raw_command_decode_accepts_what_reference_accepts(data):
    err, back = c_raw_decode(data)
    msg = RAW()
    try:
        msg._unpack(transport.bits_from_bytes(data), True)
        ref_ok = len(msg.cmd) <= 20
    except ValueError:
        ref_ok = False
    assert (err == OK) == ref_ok
    if ref_ok:
        assert back == list(msg.cmd)
    else:
        assert err == lib.AUVMPC_ERR_DIMENSION and back == []


@SETTINGS
@given(cmds=st.lists(int14, min_size=1, max_size=20), source=node, prio=priority, first_tid=tid)
def test_raw_command_frames_c_to_reference(cmds, source, prio, first_tid):
    tx = ffi.new("auvmpc_dc_tx_t *")
    assert lib.auvmpc_dc_tx_init(tx, source) == OK
    tx.n_subjects = 1
    tx.subject_dtid[0] = RAW.default_dtid
    tx.next_tid[0] = first_tid
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    arr = ffi.new("int16_t[]", cmds)
    assert lib.auvmpc_dc_publish_raw_command(tx, arr, len(cmds), prio, frames, n) == OK
    got = c_frames_list(frames, n[0])
    # bit-exact against the reference's frames, and decodable by it
    assert got == ref_frames(RAW(cmd=cmds), first_tid, source, prio)
    t = ref_decode_frames(got)
    assert list(t.payload.cmd) == cmds
    assert (t.source_node_id, t.transfer_priority, t.transfer_id) == (source, prio, first_tid)
    assert tx.next_tid[0] == (first_tid + 1) % 32


@SETTINGS
@given(cmds=st.lists(int14, max_size=20), source=node, prio=priority, tid_=tid)
def test_raw_command_frames_reference_to_c(cmds, source, prio, tid_):
    rx = Receiver()
    frames = ref_frames(RAW(cmd=cmds), tid_, source, prio)
    outcomes = [rx.feed(i, d) for i, d in frames]
    assert outcomes == ["pending"] * (len(frames) - 1) + ["transfer"]
    assert (rx.out.id.source_node, rx.out.id.priority, rx.out.transfer_id) == (source, prio, tid_)
    assert rx.out.id.data_type_id == 1030
    err, back = c_raw_decode(rx.payload())
    assert err == OK and back == cmds


# ------------------------------------------------------------ esc.Status


status_values = st.fixed_dictionaries({
    "error_count": st.integers(0, 2**32 - 1),
    "voltage": f32, "current": f32, "temperature": f32,
    "rpm": st.integers(-131072, 131071),
    "power_rating_pct": st.integers(0, 127),
    "esc_index": st.integers(0, 31),
})


@SETTINGS
@given(v=status_values)
def test_esc_status_encode_matches_reference(v):
    ref = bytes(ref_transfer(STATUS(**v), 0, 1, 0).payload)
    assert c_status_encode(v) == ref


@SETTINGS
@given(v=status_values, source=node, prio=priority, tid_=tid)
def test_esc_status_reference_frames_to_c(v, source, prio, tid_):
    msg = STATUS(**v)
    rx = Receiver()
    for can_id, data in ref_frames(msg, tid_, source, prio):
        outcome = rx.feed(can_id, data)
    assert outcome == "transfer" and rx.out.id.data_type_id == 1034
    got = c_status_decode(rx.payload())
    for k in STATUS_FIELDS:
        assert same_float(got[k], getattr(msg, k)), k


@SETTINGS
@given(v=status_values, source=node, prio=priority, tid_=tid)
def test_esc_status_c_frames_to_reference(v, source, prio, tid_):
    payload = c_status_encode(v)
    ident = ffi.new("auvmpc_dc_id_t *", {"priority": prio, "data_type_id": 1034, "source_node": source})
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_frames_from_transfer(ident, sig_of(STATUS), tid_, payload, len(payload), frames, n) == OK
    t = ref_decode_frames(c_frames_list(frames, n[0]))
    c_back = c_status_decode(payload)
    for k in STATUS_FIELDS:
        assert same_float(getattr(t.payload, k), c_back[k]), k


def test_esc_status_saturates_out_of_range():
    v = {"error_count": 1, "voltage": 1e6, "current": -1e6, "temperature": 300.0, "rpm": 10**6,
         "power_rating_pct": 200, "esc_index": 40}
    back = c_status_decode(c_status_encode(v))
    assert back["voltage"] == 65504.0 and back["current"] == -65504.0
    assert back["rpm"] == 131071 and back["power_rating_pct"] == 127 and back["esc_index"] == 31


# ------------------------------------------------------------ NodeStatus


node_values = st.fixed_dictionaries({
    "uptime_sec": st.integers(0, 2**32 - 1), "health": st.integers(0, 3), "mode": st.integers(0, 7),
    "sub_mode": st.integers(0, 7), "vendor_specific_status_code": st.integers(0, 65535),
})


@SETTINGS
@given(v=node_values, source=node, prio=priority)
def test_node_status_both_ways(v, source, prio):
    msg = NODE_STATUS(**v)
    assert c_node_encode(v) == bytes(ref_transfer(msg, 0, source, prio).payload)
    # C publisher -> reference
    tx = ffi.new("auvmpc_dc_tx_t *")
    assert lib.auvmpc_dc_tx_init(tx, source) == OK
    status = ffi.new("auvmpc_dc_node_status_t *", v)
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_publish_node_status(tx, status, prio, frames, n) == OK
    assert n[0] == 1
    got = c_frames_list(frames, 1)
    assert got == ref_frames(msg, 0, source, prio)
    t = ref_decode_frames(got)
    assert {k: getattr(t.payload, k) for k in NODE_FIELDS} == v
    # reference -> C receiver
    rx = Receiver()
    assert rx.feed(*got[0]) == "transfer"
    back = ffi.new("auvmpc_dc_node_status_t *")
    assert lib.auvmpc_dc_node_status_decode(rx.payload(), rx.out.len, back) == OK
    assert {k: getattr(back, k) for k in NODE_FIELDS} == v


# ------------------------------------------------------------ transfer ids


def test_transfer_ids_per_subject_wrap_at_32():
    tx = ffi.new("auvmpc_dc_tx_t *")
    assert lib.auvmpc_dc_tx_init(tx, 42) == OK
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    cmds = ffi.new("int16_t[8]", list(range(8)))
    status = ffi.new("auvmpc_dc_node_status_t *")
    seen_raw, seen_node = [], []
    for k in range(40):
        assert lib.auvmpc_dc_publish_raw_command(tx, cmds, 8, 16, frames, n) == OK
        seen_raw.append(frames[n[0] - 1].data[frames[n[0] - 1].len - 1] & 0x1F)
        if k % 10 == 0:
            assert lib.auvmpc_dc_publish_node_status(tx, status, 16, frames, n) == OK
            seen_node.append(frames[0].data[frames[0].len - 1] & 0x1F)
    assert seen_raw == [k % 32 for k in range(40)]
    assert seen_node == [0, 1, 2, 3]
    assert tx.transfers == 44 and tx.frames == 40 * 3 + 4


def test_tx_bad_input():
    tx = ffi.new("auvmpc_dc_tx_t *")
    assert lib.auvmpc_dc_tx_init(tx, 0) == lib.AUVMPC_ERR_SETTING
    assert lib.auvmpc_dc_tx_init(tx, 128) == lib.AUVMPC_ERR_SETTING
    frames = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    cmds = ffi.new("int16_t[21]")
    assert lib.auvmpc_dc_publish_raw_command(tx, cmds, 8, 16, frames, n) == lib.AUVMPC_ERR_STATE
    assert lib.auvmpc_dc_tx_init(tx, 5) == OK
    assert lib.auvmpc_dc_publish_raw_command(tx, cmds, 21, 16, frames, n) == lib.AUVMPC_ERR_DIMENSION
    assert lib.auvmpc_dc_publish_raw_command(tx, cmds, 8, 32, frames, n) == lib.AUVMPC_ERR_SETTING
    assert n[0] == 0 and tx.transfers == 0
    big = bytes(65)
    assert lib.auvmpc_dc_tx_publish(tx, 7, 0, 0, big, 65, frames, n) == lib.AUVMPC_ERR_DIMENSION
    for dtid in range(8):
        assert lib.auvmpc_dc_tx_publish(tx, 100 + dtid, 0, 0, b"", 0, frames, n) == OK
    assert lib.auvmpc_dc_tx_publish(tx, 200, 0, 0, b"", 0, frames, n) == lib.AUVMPC_ERR_DIMENSION


# ---------------------------------------------------------- bad frames


def status_frames(source=11, tid_=5, index=2):
    msg = STATUS(error_count=1, voltage=16.0, current=2.5, temperature=300.0, rpm=1500,
                 power_rating_pct=30, esc_index=index)
    return ref_frames(msg, tid_, source, 16)


def assert_recovers(rx: Receiver):
    """Normal traffic after bad frames still goes through."""
    for can_id, data in status_frames(source=12, tid_=9, index=4)[:-1]:
        assert rx.feed(can_id, data) == "pending"
    assert rx.feed(*status_frames(source=12, tid_=9, index=4)[-1]) == "transfer"
    assert c_status_decode(rx.payload())["esc_index"] == 4


def test_bad_crc_is_dropped_and_counted():
    rx = Receiver()
    frames = status_frames()
    can_id, data = frames[1]
    frames[1] = (can_id, bytes([data[0] ^ 0x01]) + data[1:])
    outcomes = [rx.feed(i, d) for i, d in frames]
    assert outcomes[-1] == "bad_crc"
    assert rx.rx.stats.bad_crc == 1 and rx.rx.stats.transfers == 0
    assert_recovers(rx)


def test_bad_toggle_is_dropped_and_counted():
    rx = Receiver()
    frames = status_frames()
    can_id, data = frames[1]
    frames[1] = (can_id, data[:-1] + bytes([data[-1] ^ 0x20]))
    outcomes = [rx.feed(i, d) for i, d in frames]
    assert outcomes[1] == "bad_toggle"
    assert outcomes[2] == "bad_order"  # the session is gone: the last frame has no start
    assert rx.rx.stats.bad_toggle == 1 and rx.rx.stats.transfers == 0
    assert_recovers(rx)


def test_missing_start_and_wrong_order_are_dropped():
    rx = Receiver()
    frames = status_frames()
    assert rx.feed(*frames[1]) == "bad_order"
    assert rx.feed(*frames[2]) == "bad_order"
    # frames swapped: the second arrives third
    assert rx.feed(*frames[0]) == "pending"
    assert rx.feed(*frames[2]) == "bad_toggle"
    # a restart in the middle of a transfer drops the old one, keeps the new
    assert rx.feed(*frames[0]) == "pending"
    new = status_frames(tid_=6)
    assert rx.feed(*new[0]) == "pending"
    assert rx.feed(*new[1]) == "pending"
    assert rx.feed(*new[2]) == "transfer"
    assert rx.rx.stats.bad_order == 3 and rx.rx.stats.transfers == 1
    # a stray frame with another transfer id does not disturb a transfer in progress
    assert rx.feed(*frames[0]) == "pending"
    stray_id, stray = new[1]
    assert rx.feed(stray_id, stray) == "bad_order"
    assert rx.feed(*frames[1]) == "pending"
    assert rx.feed(*frames[2]) == "transfer"
    assert_recovers(rx)


def test_interleaved_transfers_of_eight_escs():
    rx = Receiver()
    per_node = [status_frames(source=20 + k, tid_=k, index=k) for k in range(8)]
    got = []
    for step in range(3):
        for k in range(8):
            if rx.feed(*per_node[k][step]) == "transfer":
                got.append(c_status_decode(rx.payload())["esc_index"])
                assert rx.out.id.source_node == 20 + k
    assert got == list(range(8))


def test_other_types_short_frames_and_timeouts():
    rx = Receiver()
    # a type nobody subscribed to (uavcan.equipment.esc.RPMCommand, 1031)
    other = ref_frames(dronecan.uavcan.equipment.esc.RPMCommand(rpm=[1, 2, 3]), 0, 9, 16)
    assert rx.feed(*other[0]) == "ignored"
    # empty frame, id above 29 bits
    assert rx.feed(status_frames()[0][0], b"") == "malformed"
    assert rx.feed(0x3FFFFFFF, b"\xc0") == "malformed"
    # a non-final frame shorter than 8 bytes
    frames = status_frames()
    assert rx.feed(frames[0][0], frames[0][1][:5] + frames[0][1][-1:]) == "malformed"
    # single frame with toggle set
    node = ref_frames(NODE_STATUS(uptime_sec=3), 0, 9, 16)[0]
    assert rx.feed(node[0], node[1][:-1] + bytes([node[1][-1] | 0x20])) == "bad_toggle"
    # an incomplete transfer times out after 2 s
    assert rx.feed(*frames[0], now_us=0) == "pending"
    assert rx.feed(*frames[1], now_us=2_500_000) == "timeout"
    # a NodeStatus longer than its 7 bytes (6 payload bytes + tail max 8) is too long: overflow
    long_payload = bytes(ref_transfer(NODE_STATUS(uptime_sec=3), 0, 9, 16).payload) + b"\x00"
    ident = ffi.new("auvmpc_dc_id_t *", {"priority": 16, "data_type_id": 341, "source_node": 9})
    cf = ffi.new("auvmpc_can_frame_t[10]")
    n = ffi.new("size_t *")
    assert lib.auvmpc_dc_frames_from_transfer(ident, sig_of(NODE_STATUS), 1, long_payload, 8, cf, n) == OK
    outcomes = [rx.feed(i, d) for i, d in c_frames_list(cf, n[0])]
    assert outcomes[-1] == "overflow"
    s = rx.rx.stats
    assert (s.ignored, s.malformed, s.bad_toggle, s.timeout, s.overflow) == (1, 3, 1, 1, 1)
    assert_recovers(rx)


def test_session_table_full_and_anonymous():
    rx = Receiver()
    for k in range(16):
        assert rx.feed(*status_frames(source=30 + k)[0], now_us=k) == "pending"
    # every slot busy: the transfer that started first (node 30) gives its slot
    # up, the new one goes through (16 start frames cannot starve it)
    frames = status_frames(source=60)
    assert [rx.feed(*f, now_us=100) for f in frames][-1] == "transfer"
    assert rx.rx.stats.no_session == 1
    assert rx.feed(*status_frames(source=30)[1], now_us=100) == "bad_order"  # node 30's was dropped
    assert rx.feed(*status_frames(source=31)[1], now_us=100) == "pending"  # the others go on
    assert rx.feed(*status_frames(source=62)[0], now_us=100) == "pending"  # the slot node 60 freed
    # once the old ones are stale, a new transfer takes a slot
    assert rx.feed(*status_frames(source=61)[0], now_us=3_000_000) == "pending"
    assert rx.rx.stats.no_session == 1 and rx.rx.stats.timeout == 1
    # anonymous NodeStatus-like frame (source 0) is ignored
    assert rx.feed(0x10000000 | (1 << 8), b"\x01\xc0") == "ignored"


def test_rx_bad_arguments():
    rx = ffi.new("auvmpc_dc_rx_t *")
    assert lib.auvmpc_dc_rx_init(rx, 128) == lib.AUVMPC_ERR_SETTING
    out = ffi.new("auvmpc_dc_transfer_t *")
    outcome = ffi.new("auvmpc_dc_rx_outcome_t *")
    frame = ffi.new("auvmpc_can_frame_t *")
    fresh = ffi.new("auvmpc_dc_rx_t *")
    assert lib.auvmpc_dc_rx_accept(fresh, frame, 0, out, outcome) == lib.AUVMPC_ERR_STATE
    assert lib.auvmpc_dc_rx_subscribe(fresh, 1030, False, 0, 35) == lib.AUVMPC_ERR_STATE
    assert lib.auvmpc_dc_rx_init(rx, 1) == OK
    assert lib.auvmpc_dc_rx_subscribe(rx, 1030, False, 0, 65) == lib.AUVMPC_ERR_SETTING
    assert lib.auvmpc_dc_rx_subscribe(rx, 300, True, 0, 10) == lib.AUVMPC_ERR_SETTING
    for k in range(8):
        assert lib.auvmpc_dc_rx_subscribe(rx, 2000 + k, False, 0, 10) == OK
    assert lib.auvmpc_dc_rx_subscribe(rx, 3000, False, 0, 10) == lib.AUVMPC_ERR_DIMENSION
    assert lib.auvmpc_dc_rx_accept(rx, ffi.NULL, 0, out, outcome) == lib.AUVMPC_ERR_NULL


@pytest.mark.parametrize("n", [0, 1, 5, 7])
def test_single_frame_payload_sizes(n):
    ident = ffi.new("auvmpc_dc_id_t *", {"priority": 3, "data_type_id": 1030, "source_node": 7})
    cf = ffi.new("auvmpc_can_frame_t[10]")
    cnt = ffi.new("size_t *")
    payload = bytes(range(n))
    assert lib.auvmpc_dc_frames_from_transfer(ident, sig_of(RAW), 4, payload, n, cf, cnt) == OK
    assert cnt[0] == 1 and cf[0].len == n + 1 and cf[0].data[n] == 0xC4
