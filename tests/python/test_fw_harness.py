"""Harness for the POSIX firmware (build/posix/auvmpc-fw) and its basic contract.

The other test_fw_*.py modules import FirmwareProcess, connect, and the
helpers from here. Each firmware runs on free 127.0.0.1 ports (port 0, the
ports it bound are read from its first line of output) with its own storage
file under pytest's tmp_path.
"""

from __future__ import annotations

import math
import os
import re
import signal
import socket
import subprocess
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import pytest
from auvmpc.monitor import load_dialect

REPO = Path(__file__).resolve().parents[2]
FW = REPO / "build" / "posix" / "auvmpc-fw"

mavlink = load_dialect()  # the generated auvmpc dialect module: common.xml plus the project's messages
from pymavlink import mavutil

mavutil.set_dialect("auvmpc")
NAN21 = [math.nan] + [0.0] * 20


def ensure_built() -> None:
    subprocess.run(["make", "-s", "posix-fw"], cwd=REPO, check=True, stdout=subprocess.DEVNULL)


class FirmwareProcess:
    """One auvmpc-fw process; stop() ends it with SIGTERM and returns its status."""

    def __init__(self, storage: Path, extra: Iterable[str] = ()):
        self.storage = storage
        self.proc = subprocess.Popen(
            [str(FW), "--mavlink-port", "0", "--can-port", "0", "--storage", str(storage), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        m = re.search(r"mavlink tcp:127\.0\.0\.1:(\d+) can tcp:127\.0\.0\.1:(\d+)", line)
        if not m:
            self.proc.kill()
            raise RuntimeError(f"auvmpc-fw did not start: {line!r} {self.proc.stderr.read() if self.proc.stderr else ''}")
        self.mavlink_port = int(m.group(1))
        self.can_port = int(m.group(2))
        self.url = f"tcp:127.0.0.1:{self.mavlink_port}"

    def stop(self, sig: int = signal.SIGTERM) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode

    def alive(self) -> bool:
        return self.proc.poll() is None


def connect(fw: FirmwareProcess) -> Any:
    """A pymavlink connection to the firmware that has seen its first heartbeat."""
    conn = mavutil.mavlink_connection(fw.url, dialect="auvmpc", source_system=255, source_component=190)
    hb = conn.wait_heartbeat(timeout=5)
    assert hb is not None, "no HEARTBEAT from the firmware"
    conn.target_system, conn.target_component = 1, 1
    return conn


def wait_msg(conn: Any, kind: str | list[str], timeout: float = 3.0,
             cond: Callable[[Any], bool] | None = None) -> Any:
    """The next message of that type (satisfying cond), or None after timeout."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = conn.recv_match(type=kind, blocking=True, timeout=max(0.01, end - time.monotonic()))
        if msg is not None and (cond is None or cond(msg)):
            return msg
    return None


def collect(conn: Any, kinds: list[str], until: Callable[[list[Any]], bool], timeout: float = 3.0) -> list[Any]:
    """Messages of these types in arrival order, until until(messages) holds or timeout."""
    got: list[Any] = []
    end = time.monotonic() + timeout
    while time.monotonic() < end and not until(got):
        m = conn.recv_match(type=kinds, blocking=True, timeout=max(0.01, end - time.monotonic()))
        if m is not None:
            got.append(m)
    return got


def send_odometry(conn: Any, t_us: int, pos=(0.0, 5.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0),
                  rates=(0.0, 0.0, 0.0), frame=mavlink.MAV_FRAME_LOCAL_NED,
                  child=mavlink.MAV_FRAME_BODY_FRD) -> None:
    conn.mav.odometry_send(t_us, frame, child, *pos, list(q), *vel, *rates, NAN21, NAN21, 0, 0, 100)


def link_stats(conn: Any, cond: Callable[[Any], bool] | None = None, timeout: float = 3.0) -> Any:
    """AUVMPC_LINK_STATS (satisfying cond), asked for with MAV_CMD_REQUEST_MESSAGE so as not to wait
    for the 1 Hz stream."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                   mavlink.MAVLINK_MSG_ID_AUVMPC_LINK_STATS, 0, 0, 0, 0, 0, 0)
        stats = wait_msg(conn, "AUVMPC_LINK_STATS", timeout=0.25, cond=cond)
        if stats is not None:
            return stats
    raise AssertionError("no AUVMPC_LINK_STATS (with the expected counters)")


def read_param(conn: Any, name: str, timeout: float = 2.0) -> Any:
    conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    return wait_msg(conn, "PARAM_VALUE", timeout, cond=lambda m: m.param_id == name)


def command(conn: Any, cmd: int, *params: float, timeout: float = 2.0) -> Any:
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    return wait_msg(conn, "COMMAND_ACK", timeout, cond=lambda m: m.command == cmd)


@pytest.fixture(scope="session", autouse=True)
def _built() -> None:
    ensure_built()


@pytest.fixture(name="fw")
def fw_fixture(tmp_path: Path):
    f = FirmwareProcess(tmp_path / "fw.storage")
    yield f
    f.stop()


@pytest.fixture(name="conn")
def conn_fixture(fw: FirmwareProcess):
    c = connect(fw)
    yield c
    c.close()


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
