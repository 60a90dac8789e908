"""MAVLink 2 signing on the POSIX firmware: key by SETUP_SIGNING, accept signed,
refuse unsigned / wrongly signed / replayed / stale changes, keep the key."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from fw_harness import (
    FirmwareProcess,
    connect,
    link_stats,
    mavlink,
    read_param,
    wait_msg,
)

KEY = bytes(range(1, 33))
REAL = mavlink.MAV_PARAM_TYPE_REAL32


def now_ts() -> int:
    """Signing timestamp: 10 us units since 2015-01-01."""
    return int((time.time() - 1420070400) * 100_000)


def key_vehicle(conn: Any, key: bytes = KEY) -> None:
    conn.setup_signing(key, sign_outgoing=True)
    conn.mav.setup_signing_send(1, 1, list(key), now_ts())
    text = wait_msg(conn, "STATUSTEXT", cond=lambda m: "signing" in m.text)
    assert text is not None and "key set" in text.text


def foreign_frame(msg_factory, key: bytes, link_id: int, timestamp: int) -> bytes:
    """A frame signed by another sender (its own MAVLink object and stream)."""
    other = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    other.signing.secret_key = key
    other.signing.sign_outgoing = True
    other.signing.link_id = link_id
    other.signing.timestamp = timestamp
    return msg_factory(other).pack(other)


def set_speed_frame(value: float):
    return lambda mav: mav.param_set_encode(1, 1, b"MIS_SPEED", value, REAL)


def assert_no_echo(conn: Any, name: str, timeout: float = 0.7) -> None:
    assert wait_msg(conn, "PARAM_VALUE", timeout=timeout, cond=lambda m: m.param_id == name) is None


def test_signing_accepts_signed_and_refuses_the_rest(tmp_path: Path) -> None:
    storage = tmp_path / "sign.storage"
    fw = FirmwareProcess(storage)
    conn = connect(fw)
    try:
        key_vehicle(conn)
        base = link_stats(conn).rx_bad_signature
        # Signed: accepted.
        conn.mav.param_set_send(1, 1, b"MIS_SPEED", 1.25, REAL)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 1.25
        # The vehicle's own messages are signed now (pymavlink checked them against the key).
        hb = wait_msg(conn, "HEARTBEAT")
        assert hb.get_msgbuf()[2] & 0x01  # MAVLINK_IFLAG_SIGNED
        # Unsigned change: refused, the value stays.
        conn.mav.signing.sign_outgoing = False
        conn.mav.param_set_send(1, 1, b"MIS_SPEED", 2.0, REAL)
        assert_no_echo(conn, "MIS_SPEED")
        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait_msg(conn, "COMMAND_ACK", timeout=0.7) is None
        conn.mav.mission_count_send(1, 1, 1, 0)
        assert wait_msg(conn, "MISSION_REQUEST_INT", timeout=0.7) is None
        # ... while reading stays open to everyone.
        assert read_param(conn, "MIS_SPEED").param_value == 1.25
        conn.mav.signing.sign_outgoing = True
        # Wrong key.
        conn.write(foreign_frame(set_speed_frame(3.0), bytes(32 * [7]), link_id=9, timestamp=now_ts()))
        assert_no_echo(conn, "MIS_SPEED")
        # Replay of a correctly signed frame.
        frame = conn.mav.param_set_encode(1, 1, b"MIS_SPEED", 0.75, REAL).pack(conn.mav)
        conn.write(frame)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 0.75
        conn.mav.param_set_send(1, 1, b"MIS_SPEED", 0.5, REAL)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 0.5
        conn.write(frame)  # same bytes again
        assert_no_echo(conn, "MIS_SPEED")
        # Right key, new stream, timestamp two minutes old: stale.
        conn.write(foreign_frame(set_speed_frame(4.0), KEY, link_id=33, timestamp=now_ts() - 120 * 100_000))
        assert_no_echo(conn, "MIS_SPEED")
        assert read_param(conn, "MIS_SPEED").param_value == 0.5
        stats = link_stats(conn, cond=lambda s: s.rx_bad_signature >= base + 6)
        assert stats.rx_bad_signature == base + 6
    finally:
        conn.close()
        assert fw.stop() == 0
    # The key survives a restart.
    fw2 = FirmwareProcess(storage)
    conn2 = connect(fw2)
    try:
        conn2.setup_signing(KEY, sign_outgoing=False)
        conn2.mav.param_set_send(1, 1, b"MIS_SPEED", 2.0, REAL)
        assert_no_echo(conn2, "MIS_SPEED")
        conn2.mav.signing.sign_outgoing = True
        conn2.mav.param_set_send(1, 1, b"MIS_SPEED", 2.0, REAL)
        assert wait_msg(conn2, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 2.0
        # An all-zero key (sent signed) switches signing off.
        conn2.mav.signing.allow_unsigned_callback = lambda mav, msgid: True  # its answer comes unsigned
        conn2.mav.setup_signing_send(1, 1, [0] * 32, 0)
        assert wait_msg(conn2, "STATUSTEXT", cond=lambda m: "signing disabled" in m.text) is not None
        conn2.disable_signing()
        conn2.mav.param_set_send(1, 1, b"MIS_SPEED", 0.5, REAL)
        assert wait_msg(conn2, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_SPEED").param_value == 0.5
    finally:
        conn2.close()
        fw2.stop()
