"""Helpers for the POSIX firmware (build/posix/auvmpc-fw) in tests: a firmware
process on free ports, a pymavlink connection to it, waiting for messages.

The fixtures that use them (fw, conn, posix_fw) are in conftest.py; the
tests of the firmware's basic contract in test_fw_harness.py. Each firmware
runs on free 127.0.0.1 ports (port 0, the ports it bound are read from its
first line of output) with its own storage file under pytest's tmp_path.
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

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


def wait_msg(conn: Any, kind: str | list[str], timeout: float = 20.0,
             cond: Callable[[Any], bool] | None = None) -> Any:
    """The next message of that type (satisfying cond), or None after timeout."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = conn.recv_match(type=kind, blocking=True, timeout=max(0.01, end - time.monotonic()))
        if msg is not None and (cond is None or cond(msg)):
            return msg
    return None


def collect(conn: Any, kinds: list[str], until: Callable[[list[Any]], bool], timeout: float = 20.0) -> list[Any]:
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


def link_stats(conn: Any, cond: Callable[[Any], bool] | None = None, timeout: float = 20.0) -> Any:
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


def read_param(conn: Any, name: str, timeout: float = 10.0) -> Any:
    conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    return wait_msg(conn, "PARAM_VALUE", timeout, cond=lambda m: m.param_id == name)


def command(conn: Any, cmd: int, *params: float, timeout: float = 10.0) -> Any:
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    return wait_msg(conn, "COMMAND_ACK", timeout, cond=lambda m: m.command == cmd)
