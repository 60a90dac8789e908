"""The POSIX firmware's basic contract (heartbeat, clean stop, ...).

The helpers (FirmwareProcess, connect, wait_msg, ...) are in fw_harness.py,
the fixtures (fw, conn, posix_fw) in conftest.py.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
from pathlib import Path
from typing import Any

import pytest
from fw_harness import (
    FW,
    FirmwareProcess,
    command,
    connect,
    link_stats,
    mavlink,
    wait_msg,
)

# ---------------------------------------------------------------- the basics


def test_heartbeat_says_submarine_disarmed_standby(conn: Any) -> None:
    hb = wait_msg(conn, "HEARTBEAT")
    assert hb.type == mavlink.MAV_TYPE_SUBMARINE
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink.MAV_STATE_STANDBY
    # MAVLink 2 framing (magic 0xFD) on the wire.
    assert hb.get_msgbuf()[0] == 0xFD


def test_sigterm_and_sigint_stop_cleanly(tmp_path: Path) -> None:
    for sig in (signal.SIGTERM, signal.SIGINT):
        f = FirmwareProcess(tmp_path / f"s{int(sig)}.storage")
        c = connect(f)
        assert f.stop(sig) == 0
        assert "stopped" in (f.proc.stdout.read() if f.proc.stdout else "")
        c.close()


def test_bad_command_line_is_refused_with_a_message(tmp_path: Path) -> None:
    r = subprocess.run([str(FW), "--mavlink-port", "70000"], check=False, capture_output=True, text=True, timeout=5)
    assert r.returncode == 2 and "--mavlink-port" in r.stderr
    r = subprocess.run([str(FW), "--bogus"], check=False, capture_output=True, text=True, timeout=5)
    assert r.returncode == 2 and "unknown" in r.stderr
    r = subprocess.run([str(FW), "--help"], check=False, capture_output=True, text=True, timeout=5)
    assert r.returncode == 0 and "--storage" in r.stdout


def test_busy_port_is_reported(tmp_path: Path) -> None:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    port = s.getsockname()[1]
    try:
        r = subprocess.run([str(FW), "--mavlink-port", str(port), "--can-port", "0", "--storage",
                            str(tmp_path / "x")], check=False, capture_output=True, text=True, timeout=5)
        assert r.returncode == 1 and f"127.0.0.1:{port}" in r.stderr
    finally:
        s.close()


def test_timesync_is_answered(conn: Any) -> None:
    conn.mav.timesync_send(0, 123456789)
    ts = wait_msg(conn, "TIMESYNC", cond=lambda m: m.ts1 == 123456789)
    assert ts is not None and ts.tc1 > 0


def test_mavftp_gets_a_nak(conn: Any) -> None:
    # OpenFileRO (opcode 4) of the parameter file ground stations try first.
    payload = bytearray(251)
    payload[0:2] = (7).to_bytes(2, "little")
    payload[3] = 4
    name = b"@PARAM/param.pck"
    payload[4] = len(name)
    payload[12:12 + len(name)] = name
    conn.mav.file_transfer_protocol_send(0, 1, 1, list(payload))
    reply = wait_msg(conn, "FILE_TRANSFER_PROTOCOL")
    assert reply is not None
    p = bytes(reply.payload)
    assert int.from_bytes(p[0:2], "little") == 8  # seq + 1
    assert p[3] == 129 and p[5] == 4 and p[4] == 1  # NAK of OpenFileRO, one byte of error
    assert p[12] == 10  # FileNotFound


def test_unknown_command_is_unsupported_and_counted(conn: Any) -> None:
    before = link_stats(conn).command_rejected
    ack = command(conn, mavlink.MAV_CMD_DO_SET_SERVO, 1, 1500)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_UNSUPPORTED
    assert link_stats(conn, cond=lambda s: s.command_rejected > before).command_rejected == before + 1


def test_autopilot_version_on_request(conn: Any) -> None:
    ack = command(conn, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    av = wait_msg(conn, "AUTOPILOT_VERSION")
    assert av is not None
    assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert av.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST


def test_firmware_process_is_not_left_running(tmp_path: Path) -> None:
    f = FirmwareProcess(tmp_path / "p.storage")
    pid = f.proc.pid
    assert f.stop() == 0
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
