"""The MAVLink side of a HIL run: one TCP connection to the firmware, the
project's dialect (pymavlink, generated from firmware/protocol/auvmpc.xml),
a telemetry log (.tlog: 8-byte big-endian microsecond timestamp, then the raw
frame, both directions) and an optional ground-station link that gets every
byte the firmware sends and whose bytes go to the firmware (``--gcs``).
"""

from __future__ import annotations

import select
import socket
import struct
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

from auvmpc.monitor import load_dialect

from .errors import HilError

dialect = load_dialect()

HIL_SYSID = 255
HIL_COMPID = 190  # MAV_COMP_ID_MISSIONPLANNER: a ground-side component
FW_SYSID = 1
FW_COMPID = 1


class MavEndpoint:
    """MAVLink 2 over TCP to the firmware, with tlog and GCS forwarding."""

    def __init__(self, port: int, tlog: str | None = None, gcs: str | None = None, connect_timeout: float = 5.0):
        end = time.monotonic() + connect_timeout
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
                break
            except OSError as exc:
                if time.monotonic() > end:
                    raise HilError(f"MAVLink: cannot connect to 127.0.0.1:{port}: {exc}", "connection") from None
                time.sleep(0.05)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.setblocking(False)
        self.mav = dialect.MAVLink(None, srcSystem=HIL_SYSID, srcComponent=HIL_COMPID)
        self.mav.robust_parsing = True
        self.rx_counts: Counter[str] = Counter()
        self.tx_counts: Counter[str] = Counter()
        self.statustext: list[str] = []
        self.last: dict[str, Any] = {}
        self.esc_status: list[Any] = []
        self.tlog = open(tlog, "wb") if tlog else None  # noqa: SIM115 - closed in close()
        self.gcs = None
        if gcs:
            from pymavlink import mavutil

            try:
                self.gcs = mavutil.mavlink_connection(gcs, source_system=HIL_SYSID, dialect="auvmpc")
            except Exception as exc:  # noqa: BLE001 - pymavlink raises many kinds
                raise HilError(f"--gcs {gcs}: cannot open: {exc}", "bad_input") from None
        self.closed_peer = False
        self._backlog: list[Any] = []  # read by wait() after the message it returned
        # Run validity (expect_vehicle): the first reason the run stopped being the one asked for.
        self._expect_mode: int | None = None
        self._mission = False
        self._mission_done = False
        self.invalid: str | None = None

    def expect_vehicle(self, custom_mode: int, mission: bool = False) -> None:
        """From now on the vehicle must stay armed, in custom_mode, with navigation: the first
        HEARTBEAT, AUVMPC_MPC_STATUS or STATUSTEXT that says otherwise sets self.invalid.
        mission: the run flies an uploaded mission (AUTO), whose end is part of the run: once
        the firmware says it holds at the last item, POSHOLD without a running trajectory is
        what is expected."""
        self._expect_mode = custom_mode
        self._mission = mission
        self._mission_done = False
        self.invalid = None

    def _check_vehicle(self, m: Any) -> None:
        kind = m.get_type()
        if self._expect_mode is None or self.invalid is not None or m.get_srcSystem() != FW_SYSID:
            return
        if kind == "STATUSTEXT" and self._mission and m.text == "armed: holding position":
            self._mission_done = True  # the mission's last item reached: the run holds there
            self._expect_mode = dialect.AUVMPC_MODE_POSHOLD
            return
        if kind == "HEARTBEAT":
            if not m.base_mode & dialect.MAV_MODE_FLAG_SAFETY_ARMED:
                self.invalid = "the vehicle was disarmed during the run (HEARTBEAT)"
            elif m.custom_mode != self._expect_mode:
                self.invalid = (f"the vehicle switched mode during the run: custom_mode {m.custom_mode}, "
                                f"expected {self._expect_mode} (HEARTBEAT)")
            elif m.system_status == dialect.MAV_STATE_CRITICAL:
                self.invalid = "the vehicle lost navigation during the run (HEARTBEAT CRITICAL)"
        elif kind == "AUVMPC_MPC_STATUS":
            if not m.flags & dialect.AUVMPC_MPC_FLAGS_ARMED:
                self.invalid = "the vehicle was disarmed during the run (AUVMPC_MPC_STATUS)"
            elif m.flags & dialect.AUVMPC_MPC_FLAGS_FAILSAFE:
                self.invalid = "the vehicle lost navigation during the run (failsafe, AUVMPC_MPC_STATUS)"
            elif not m.flags & dialect.AUVMPC_MPC_FLAGS_TRAJECTORY_RUNNING and not self._mission_done:
                self.invalid = "the trajectory stopped during the run (mode switched; AUVMPC_MPC_STATUS)"
        elif kind == "STATUSTEXT" and ("failsafe" in m.text or m.text == "disarmed" or m.text.startswith("mode ")):
            self.invalid = f"the firmware said {m.text!r} during the run"

    def close(self) -> None:
        try:
            self.sock.close()
        finally:
            if self.tlog is not None:
                self.tlog.close()
                self.tlog = None
            if self.gcs is not None:
                self.gcs.close()
                self.gcs = None

    def _log(self, raw: bytes) -> None:
        if self.tlog is not None:
            self.tlog.write(struct.pack(">Q", int(time.time() * 1e6)) + raw)

    # -------------------------------------------------------------------- send

    def send(self, msg) -> None:
        raw = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self._write(raw)
        self.tx_counts[msg.get_type()] += 1
        self._log(raw)

    def _write(self, raw: bytes) -> None:
        try:
            self.sock.setblocking(True)
            self.sock.sendall(raw)
        except OSError as exc:
            raise HilError(f"MAVLink connection to the firmware dropped: {exc}", "connection") from None
        finally:
            try:
                self.sock.setblocking(False)
            except OSError:
                pass

    # ----------------------------------------------------------------- receive

    def pump(self, timeout: float = 0.0) -> list[Any]:
        """Read what has arrived (waiting at most timeout), parse, log, forward; the messages.

        Messages that a wait() left over from its last read count as seen (they were logged).
        """
        self._backlog.clear()
        return self._pump(timeout)

    def _pump(self, timeout: float) -> list[Any]:
        out: list[Any] = []
        if self.gcs is not None:
            self._from_gcs()
        try:
            r, _, _ = select.select([self.sock], [], [], timeout)
        except (OSError, ValueError) as exc:
            raise HilError(f"MAVLink connection to the firmware dropped: {exc}", "connection") from None
        if not r:
            return out
        try:
            data = self.sock.recv(65536)
        except BlockingIOError:
            return out
        except OSError as exc:
            raise HilError(f"MAVLink connection to the firmware dropped: {exc}", "connection") from None
        if not data:
            self.closed_peer = True
            raise HilError("MAVLink connection to the firmware dropped (closed by the firmware)", "connection")
        if self.gcs is not None:
            try:
                self.gcs.write(data)
            except OSError:
                pass  # a ground station that went away does not stop the run
        msgs = self.mav.parse_buffer(data) or []
        for m in msgs:
            kind = m.get_type()
            if kind == "BAD_DATA":
                self.rx_counts["BAD_DATA"] += 1
                continue
            self.rx_counts[kind] += 1
            self.last[kind] = m
            self._log(m.get_msgbuf())
            self._check_vehicle(m)
            if kind == "STATUSTEXT":
                self.statustext.append(m.text)
            elif kind == "AUVMPC_ESC_STATUS":
                self.esc_status.append(m)
            out.append(m)
        return out

    def _from_gcs(self) -> None:
        if self.gcs is None:
            return
        for _ in range(16):
            try:
                data = self.gcs.recv()
            except OSError:
                return
            if not data:
                return
            self._write(bytes(data) if not isinstance(data, bytes) else data)
            self.tx_counts["gcs_bytes"] += len(data)

    def wait(self, pred: Callable[[Any], bool], timeout: float, what: str, alive=None) -> Any:
        """The first message satisfying pred, or HilError("timeout") naming what.

        The messages read after it in the same read are kept for the next wait()."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                if alive is not None:
                    alive()
                raise HilError(f"MAVLink: no {what} from the firmware within {timeout:g} s", "timeout")
            msgs, self._backlog = self._backlog or self._pump(min(left, 0.05)), []
            for k, m in enumerate(msgs):
                if pred(m):
                    self._backlog = msgs[k + 1:]  # the next wait() looks at these first
                    return m
            if alive is not None:
                alive()

    def command(self, cmd: int, *params: float, timeout: float = 3.0, alive=None) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.send(self.mav.command_long_encode(FW_SYSID, FW_COMPID, cmd, 0, *p))
        ack = self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd, timeout,
                        f"COMMAND_ACK of command {cmd}", alive)
        return int(ack.result)
