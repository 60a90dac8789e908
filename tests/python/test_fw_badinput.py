"""Bad input to the POSIX firmware: each is dropped or refused and counted, and
valid traffic after it is answered as before; the process never dies."""

from __future__ import annotations

import math
import random
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fw_harness import (
    FirmwareProcess,
    connect,
    link_stats,
    mavlink,
    read_param,
    send_odometry,
    wait_msg,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

# Enough idle bytes to finish any frame a garbage prefix may have opened
# (the longest MAVLink 2 frame is 280 bytes).
FLUSH = bytes(300)


def good_exchange(conn: Any, fw: FirmwareProcess) -> None:
    assert fw.alive()
    m = read_param(conn, "MPC_TS")
    assert m is not None and m.param_value == 0.5


def frame_of(conn: Any, msg: Any) -> bytes:
    return msg.pack(conn.mav)


def test_random_bytes_truncated_frames_bad_crc_and_unknown_ids(conn: Any, fw: FirmwareProcess) -> None:
    rng = random.Random(4)
    before = link_stats(conn)
    # Random bytes.
    conn.write(bytes(rng.randrange(256) for _ in range(4000)) + FLUSH)
    good_exchange(conn, fw)
    # A truncated frame (half of a valid PARAM_SET), then silence padding.
    f = frame_of(conn, conn.mav.param_set_encode(1, 1, b"MIS_SPEED", 3.0, mavlink.MAV_PARAM_TYPE_REAL32))
    conn.write(f[: len(f) // 2] + FLUSH)
    good_exchange(conn, fw)
    assert read_param(conn, "MIS_SPEED").param_value == 0.5
    # Bad CRC on a known message: dropped and counted.
    f = bytearray(frame_of(conn, conn.mav.param_set_encode(1, 1, b"MIS_SPEED", 3.0, mavlink.MAV_PARAM_TYPE_REAL32)))
    f[-1] ^= 0x5A
    conn.write(bytes(f))
    good_exchange(conn, fw)
    assert read_param(conn, "MIS_SPEED").param_value == 0.5
    # Unknown message id 39999 (in no dialect): a well-formed MAVLink 2 frame.
    unknown = bytes([0xFD, 4, 0, 0, 7, 255, 190]) + (39999).to_bytes(3, "little") + b"\x01\x02\x03\x04" + b"\x11\x22"
    conn.write(unknown)
    good_exchange(conn, fw)
    after = link_stats(conn, cond=lambda s: s.rx_unknown_id > before.rx_unknown_id and s.rx_bad_crc > before.rx_bad_crc)
    assert after.rx_unknown_id >= before.rx_unknown_id + 1
    assert after.rx_bad_crc >= before.rx_bad_crc + 1
    assert after.rx_frames > before.rx_frames
    # Nothing of it reached the controller.
    assert after.odometry_received == before.odometry_received


BAD_ODOMETRY = [
    {"pos": (math.nan, 5.0, 0.0)},
    {"pos": (1e7, 0.0, 0.0)},                 # absurd position
    {"vel": (math.inf, 0.0, 0.0)},
    {"vel": (0.0, 300.0, 0.0)},                # absurd speed
    {"rates": (0.0, 0.0, 1e3)},
    {"q": (0.0, 0.0, 0.0, 0.0)},              # not a rotation
    {"q": (math.nan, 0.0, 0.0, 1.0)},
    {"frame": mavlink.MAV_FRAME_GLOBAL},       # unsupported frames
    {"child": mavlink.MAV_FRAME_LOCAL_NED},
]


def test_bad_odometry_is_dropped_and_counted(conn: Any, fw: FirmwareProcess) -> None:
    send_odometry(conn, 0)
    conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_msg(conn, "COMMAND_ACK").result == mavlink.MAV_RESULT_ACCEPTED
    for k, bad in enumerate(BAD_ODOMETRY, start=1):
        t = k * 500_000
        before = link_stats(conn)
        send_odometry(conn, t, **bad)
        stats = link_stats(conn, cond=lambda s, b=before: s.odometry_rejected > b.odometry_rejected)
        assert stats.odometry_rejected == before.odometry_rejected + 1, bad
        assert stats.odometry_received == before.odometry_received
        assert stats.control_steps == before.control_steps
        # The next good ODOMETRY runs the step that was due, with a finite tau.
        send_odometry(conn, t)
        act = wait_msg(conn, "ACTUATOR_OUTPUT_STATUS", cond=lambda m, t=t: m.time_usec == t)
        assert act is not None and all(math.isfinite(v) for v in act.actuator[:5])
        assert link_stats(conn, cond=lambda s, b=before: s.control_steps > b.control_steps).control_steps == (
            before.control_steps + 1)
    good_exchange(conn, fw)


@pytest.fixture(scope="module")
def shared_fw(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[FirmwareProcess, Any]]:
    f = FirmwareProcess(Path(tmp_path_factory.mktemp("fuzz")) / "fuzz.storage")
    c = connect(f)
    yield f, c
    c.close()
    assert f.stop() == 0  # still alive and stopping cleanly after all of it


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(blob=st.binary(min_size=1, max_size=600), with_magic=st.booleans())
def test_fuzzed_streams_never_break_the_endpoint(shared_fw: tuple[FirmwareProcess, Any], blob: bytes,
                                                 with_magic: bool) -> None:
    fw_, conn_ = shared_fw
    data = (b"\xfd" + blob) if with_magic else blob  # force the parser into a frame now and then
    conn_.write(data + FLUSH)
    good_exchange(conn_, fw_)
