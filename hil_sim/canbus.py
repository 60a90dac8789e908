"""The vehicle's side of the CAN bus: python-can's ``slcan`` interface on the
firmware's SLCAN TCP stream, DroneCAN transfers through the ``dronecan``
package.

What the firmware may send: ``uavcan.equipment.esc.RawCommand`` (1030) and
``uavcan.protocol.NodeStatus`` (341), as extended data frames from node 10.
Anything else (a standard, remote or FD frame, another data type, a bad
transfer, a line python-can cannot parse) stops the run with a
:class:`HilError` naming it: the firmware is not behaving as specified.
"""

from __future__ import annotations

import contextlib
import itertools
import socket
import time
from dataclasses import dataclass, field
from typing import ClassVar

import can
import dronecan
from dronecan import transport

from .errors import HilError

FIRMWARE_NODE = 10
ESC_NODE_BASE = 20
RAW_COMMAND = dronecan.uavcan.equipment.esc.RawCommand
ESC_STATUS = dronecan.uavcan.equipment.esc.Status
NODE_STATUS = dronecan.uavcan.protocol.NodeStatus
RAW_COMMAND_DTID = RAW_COMMAND.default_dtid
NODE_STATUS_DTID = NODE_STATUS.default_dtid
PRIORITY_ESC_STATUS = 16
PRIORITY_NODE_STATUS = 24


class _BufferedSocketPort:
    """A drop-in for the pyserial port python-can's slcan bus reads from.

    pyserial's ``socket://`` port answers ``in_waiting`` with 0 or 1 and reads
    byte by byte with a select() each, so python-can's byte loop costs two
    system calls per character. This keeps a buffer: one recv() takes all that
    has arrived, ``in_waiting`` is the buffered count, ``read(1)`` pops. The
    SLCAN parsing stays python-can's. A closed peer raises, as pyserial does.
    """

    def __init__(self, port):
        self._port = port
        self._sock = port._socket
        self._buf = bytearray()
        self._closed_peer = False
        self._out: bytearray | None = None  # while batching: what write() collected

    def _fill(self, timeout: float | None) -> None:
        import select

        if self._closed_peer:
            raise ConnectionError("socket disconnected")
        r, _, _ = select.select([self._sock], [], [], timeout)
        if r:
            data = self._sock.recv(65536)
            if not data:
                self._closed_peer = True
                raise ConnectionError("socket disconnected")
            self._buf += data

    def read_line(self, timeout: float | None) -> str | None:
        """The next SLCAN answer, up to and including its CR (or BEL, an error), as python-can's
        _read() returns it; None when none is complete within timeout.

        Raises:
            ValueError: the line is not ASCII (python-can would fail to decode it too).
            ConnectionError: the peer closed the connection.
        """
        end = None if timeout is None else time.monotonic() + timeout
        while True:
            cr, bel = self._buf.find(b"\r"), self._buf.find(b"\x07")
            k = cr if bel < 0 else bel if cr < 0 else min(cr, bel)
            if k >= 0:
                line = bytes(self._buf[: k + 1])
                del self._buf[: k + 1]
                return line.decode("ascii")
            left = None if end is None else end - time.monotonic()
            if left is not None and left <= 0:
                return None
            self._fill(left)

    @property
    def in_waiting(self) -> int:
        if not self._buf:
            self._fill(0)
        return len(self._buf)

    def read(self, size: int = 1) -> bytes:
        if not self._buf:
            self._fill(self._port.timeout)
        out = bytes(self._buf[:size])
        del self._buf[:size]
        return out

    def write(self, data: bytes) -> int:
        if self._out is not None:
            self._out += data
        else:
            self._sock.sendall(data)
        return len(data)

    def begin_batch(self) -> None:
        self._out = bytearray()

    def end_batch(self) -> None:
        data, self._out = self._out, None
        if data:
            self._sock.sendall(data)

    def flush(self) -> None:
        pass

    def reset_input_buffer(self) -> None:
        self._buf.clear()

    @property
    def write_timeout(self):
        return self._port.write_timeout

    @write_timeout.setter
    def write_timeout(self, value) -> None:
        pass  # sendall on a blocking loopback socket

    def close(self) -> None:
        # pyserial's close() sleeps 0.3 s "for quick reconnects"; nobody reconnects here.
        try:
            self._sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._sock.close()
        self._port._socket = None
        self._port.is_open = False

    def fileno(self) -> int:
        return self._sock.fileno()


@dataclass
class CanStats:
    """What crossed the bus, counted on the vehicle side."""

    frames_rx: int = 0
    frames_tx: int = 0
    raw_commands: int = 0
    raw_commands_unsolicited: int = 0  # zero repeats of a disarmed firmware, read by discard_pending()
    firmware_node_status: int = 0
    esc_status_tx: int = 0
    esc_node_status_tx: int = 0
    last_firmware_health: int | None = None
    last_firmware_uptime: int | None = None
    raw_command_transfer_ids: list[int] = field(default_factory=list)

    def as_dict(self) -> dict:
        d = dict(self.__dict__)
        tids = d.pop("raw_command_transfer_ids")
        # RawCommand transfer ids must count up by one (mod 32): a gap is a lost or repeated transfer
        d["raw_command_tid_gaps"] = sum(1 for a, b in itertools.pairwise(tids) if b != (a + 1) % 32)
        return d


class CanEndpoint:
    """python-can slcan bus to the firmware plus DroneCAN reassembly and publishing."""

    def __init__(self, port: int, bitrate: int = 1_000_000, connect_timeout: float = 5.0, shared: bool = False):
        """port: the firmware's SLCAN stream, or with shared=True an SlcanHub's, where other
        nodes talk too: then only the firmware's message frames (source node FIRMWARE_NODE) are
        taken, and everything else on the bus (other nodes, services, standard frames) is
        ignored instead of stopping the run."""
        self.shared = shared
        end = time.monotonic() + connect_timeout
        while True:
            try:
                self.bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", bitrate=bitrate,
                                   sleep_after_open=0)
                break
            except (can.CanError, OSError, ValueError) as exc:
                if time.monotonic() > end:
                    raise HilError(f"CAN: cannot open slcan on 127.0.0.1:{port}: {exc}", "connection") from None
                time.sleep(0.05)
        orig = getattr(self.bus, "serialPortOrig", None)
        if orig is not None and hasattr(orig, "_socket"):
            port = _BufferedSocketPort(orig)
            self.bus.serialPortOrig = port
            # python-can's _read() takes a line byte by byte (two calls per character);
            # this hands it the whole line, which its _recv_internal() then parses as before
            self.bus._read = port.read_line
        self.manager = transport.TransferManager()
        self.stats = CanStats()
        self._tid: dict[tuple[int, int], int] = {}

    def close(self) -> None:
        try:
            self.bus.shutdown()
        except Exception:  # noqa: BLE001, S110 - the peer may already be gone
            pass

    # ----------------------------------------------------------------- receive

    def _recv_frame(self, timeout: float, step: int | None):
        if not self.shared:
            return self._recv_one(timeout, step)
        end = time.monotonic() + timeout
        while True:
            msg = self._recv_one(max(0.0, end - time.monotonic()), step, lenient=True)
            if msg is None or self._is_firmware_message(msg):
                return msg
            if time.monotonic() >= end:
                return None

    @staticmethod
    def _is_firmware_message(msg) -> bool:
        """A DroneCAN message frame of the firmware's node (CAN id bits 0-6 the source node,
        bit 7 set for a service)."""
        cid = msg.arbitration_id
        return (msg.is_extended_id and not msg.is_remote_frame and not msg.is_fd and not msg.is_error_frame
                and cid & 0x7F == FIRMWARE_NODE and not cid & 0x80)

    def _recv_one(self, timeout: float, step: int | None, lenient: bool = False):
        try:
            msg = self.bus.recv(timeout=timeout)
        except (ValueError, IndexError) as exc:
            raise HilError(f"malformed SLCAN line from the firmware at step {step}: {exc}", "malformed_slcan",
                           step) from None
        except (can.CanError, OSError, ConnectionError) as exc:
            raise HilError(f"CAN connection to the firmware dropped at step {step}: {exc}", "connection",
                           step) from None
        if msg is None:
            return None
        if lenient and not self._is_firmware_message(msg):
            return msg  # another node's: the caller skips it
        if not msg.is_extended_id or msg.is_remote_frame or msg.is_fd or msg.is_error_frame:
            kind = ("standard" if not msg.is_extended_id else "remote" if msg.is_remote_frame
                    else "FD" if msg.is_fd else "error")
            raise HilError(
                f"CAN frame of the wrong type from the firmware at step {step}: {kind} frame "
                f"id 0x{msg.arbitration_id:X} (DroneCAN uses extended data frames only)", "wrong_frame", step)
        if len(msg.data) != msg.dlc:
            raise HilError(f"malformed SLCAN line from the firmware at step {step}: id 0x{msg.arbitration_id:X} "
                           f"announces {msg.dlc} data bytes and carries {len(msg.data)}", "malformed_slcan", step)
        if len(msg.data) == 0:
            raise HilError(f"CAN frame without a tail byte from the firmware at step {step}: "
                           f"id 0x{msg.arbitration_id:X}", "wrong_frame", step)
        self.stats.frames_rx += 1
        return msg

    def _on_transfer(self, frames, step: int | None):
        t = transport.Transfer()
        try:
            t.from_frames(frames)
        except transport.TransferError as exc:
            raise HilError(f"bad DroneCAN transfer from the firmware at step {step}: {exc}", "bad_transfer",
                           step) from None
        if t.service_not_message or t.source_node_id != FIRMWARE_NODE:
            raise HilError(
                f"unexpected DroneCAN transfer at step {step}: from node {t.source_node_id}"
                f"{' (service)' if t.service_not_message else ''}, expected messages of node {FIRMWARE_NODE}",
                "wrong_frame", step)
        return t

    def wait_raw_command(self, timeout: float, step: int | None, alive=None) -> list[int]:
        """The next RawCommand's commands; NodeStatus transfers on the way are recorded.

        alive: optional callable raising HilError when the firmware is gone (checked while waiting).
        Raises:
            HilError: timeout (kind "timeout"), or any bad frame / transfer.
        """
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                if alive is not None:
                    alive()
                raise HilError(
                    f"no RawCommand from the firmware for step {step} within {timeout:g} s "
                    "(firmware wedged, or it refused the ODOMETRY)", "timeout", step)
            msg = self._recv_frame(min(left, 0.05), step)
            if msg is None:
                if alive is not None:
                    alive()
                continue
            cmd = self._take(msg, step)
            if cmd is not None:
                self.stats.raw_commands += 1
                return cmd

    def _take(self, msg, step: int | None) -> list[int] | None:
        """Feed one frame to the reassembly: the commands of a RawCommand it completes, else None
        (a NodeStatus is recorded)."""
        frames = self.manager.receive_frame(transport.Frame(msg.arbitration_id, msg.data))
        if frames is None:
            return None
        t = self._on_transfer(frames, step)
        if t.data_type_id == RAW_COMMAND_DTID:
            cmd = [int(c) for c in t.payload.cmd]
            if len(cmd) != 8:
                raise HilError(f"RawCommand with {len(cmd)} elements at step {step}, expected 8",
                               "bad_transfer", step)
            self.stats.raw_command_transfer_ids.append(int(t.transfer_id))
            return cmd
        if t.data_type_id == NODE_STATUS_DTID:
            self.stats.firmware_node_status += 1
            self.stats.last_firmware_health = int(t.payload.health)
            self.stats.last_firmware_uptime = int(t.payload.uptime_sec)
            return None
        raise HilError(f"unexpected DroneCAN data type {t.data_type_id} from the firmware at step {step}",
                       "wrong_frame", step)

    def discard_pending(self, step: int | None = None) -> int:
        """Read, without waiting, what the firmware sent before the ODOMETRY about to go out, so
        that the RawCommand waited for next is the one answering it: a disarmed firmware repeats
        zero commands on its own (docs/protocol.md). Returns the RawCommands discarded (counted in
        raw_commands_unsolicited; their transfer ids stay in the sequence)."""
        n = 0
        while (msg := self._recv_frame(0.0, step)) is not None:
            if self._take(msg, step) is not None:
                n += 1
        self.stats.raw_commands_unsolicited += n
        return n

    # ------------------------------------------------------------------- send

    def publish(self, msg, source_node: int, priority: int) -> None:
        """Send one DroneCAN message as node source_node (transfer ids per node and type)."""
        t = transport.Transfer(transfer_id=0, source_node_id=source_node, payload=msg,
                               transfer_priority=priority)
        key = (source_node, t.data_type_id)
        tid = self._tid.get(key, 0)
        self._tid[key] = (tid + 1) % 32
        t.transfer_id = tid
        for f in t.to_frames():
            self.send_raw(f.message_id, bytes(f.bytes))

    @contextlib.contextmanager
    def batched(self):
        """Frames sent inside go out in one write (python-can formats each line, one sendall for all)."""
        port = self.bus.serialPortOrig
        if not isinstance(port, _BufferedSocketPort):
            yield
            return
        port.begin_batch()
        try:
            yield
        finally:
            try:
                port.end_batch()
            except OSError as exc:
                raise HilError(f"CAN connection to the firmware dropped while sending: {exc}",
                               "connection") from None

    def send_raw(self, can_id: int, data: bytes, extended: bool = True) -> None:
        try:
            self.bus.send(can.Message(arbitration_id=can_id, is_extended_id=extended, data=data))
        except (can.CanError, OSError, ConnectionError) as exc:
            raise HilError(f"CAN connection to the firmware dropped while sending: {exc}", "connection") from None
        self.stats.frames_tx += 1

    def send_line(self, text: bytes) -> None:
        """Raw bytes on the SLCAN stream (tests: malformed lines)."""
        try:
            self.bus.serialPortOrig.write(text)
        except OSError as exc:
            raise HilError(f"CAN connection dropped while sending: {exc}", "connection") from None


# ------------------------------------------------------------------ the bus


class SlcanHub:
    """A CAN bus several SLCAN nodes can join: a hub on 127.0.0.1 TCP.

    The firmware has one SLCAN stream (its adapter); the hub holds it
    (``upstream``, opened once at 1 Mbit/s) and accepts any number of peers
    on its own port, each an SLCAN client as python-can's ``slcan``
    interface or ``dronecan.make_node('socket://127.0.0.1:PORT',
    bustype='slcan')`` opens it. A frame line (``T``/``t``/``R``/``r``/``D``/
    ``d``/``B``/``b``) from a peer goes to the firmware and to every other
    peer; a frame line from the firmware goes to every peer: what a real bus
    does (a sender does not see its own frame). A peer's adapter commands
    (open, close, bit rate, version, ...) are answered by the hub itself and
    never reach the firmware, so that a second node cannot close the
    firmware's channel; the firmware's answers to forwarded frames (CR,
    ``Z``, BEL) are dropped. A peer leaving is dropped alone; the firmware's
    stream closing ends the hub (peers are disconnected, so that they see
    it). Runs in a daemon thread until close().
    """

    _FRAME_CHARS: ClassVar[frozenset[int]] = frozenset(b"TtRrDdBb")
    _ANSWERS: ClassVar[dict[int, bytes]] = {ord("V"): b"V0100\r", ord("v"): b"v0100\r", ord("N"): b"NAUV1\r", ord("F"): b"F00\r"}

    def __init__(self, upstream_port: int, port: int = 0, connect_timeout: float = 5.0):
        import threading

        end = time.monotonic() + connect_timeout
        while True:
            try:
                self.up = socket.create_connection(("127.0.0.1", upstream_port), timeout=1.0)
                break
            except OSError as exc:
                if time.monotonic() > end:
                    raise HilError(f"CAN: cannot reach the firmware's SLCAN on 127.0.0.1:{upstream_port}: {exc}",
                                   "connection") from None
                time.sleep(0.05)
        self.up.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.up.sendall(b"C\rS8\rO\r")  # the firmware's channel: closed, 1 Mbit/s, open
        self.srv = socket.socket()
        self.srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.srv.bind(("127.0.0.1", port))
        except OSError as exc:
            self.up.close()
            self.srv.close()
            raise HilError(f"CAN bus: cannot listen on 127.0.0.1:{port}: {exc}", "setup") from None
        self.srv.listen(16)
        self.port = int(self.srv.getsockname()[1])
        self.peers: dict[socket.socket, bytearray] = {}
        self.frames_from_firmware = 0
        self.frames_from_peers = 0
        self.malformed_from_peers = 0
        self.peers_seen = 0
        self.upstream_closed = False
        self._up_buf = bytearray()
        self._stop = False
        self._wake_r, self._wake_w = socket.socketpair()
        self._thread = threading.Thread(target=self._loop, name="slcan-hub", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------ the loop

    def _loop(self) -> None:
        import select

        while not self._stop:
            socks = [self.srv, self._wake_r, *self.peers] + ([] if self.upstream_closed else [self.up])
            try:
                ready, _, _ = select.select(socks, [], [], 0.5)
            except (OSError, ValueError):
                ready = []
                for s in list(self.peers):
                    if s.fileno() < 0:
                        self.peers.pop(s, None)
                continue
            for s in ready:
                if s is self._wake_r:
                    return
                if s is self.srv:
                    self._accept()
                elif s is self.up:
                    self._from_firmware()
                else:
                    self._from_peer(s)

    def _accept(self) -> None:
        try:
            c, _ = self.srv.accept()
        except OSError:
            return
        if self.upstream_closed:
            c.close()
            return
        c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.peers[c] = bytearray()
        self.peers_seen += 1

    @staticmethod
    def _lines(buf: bytearray) -> list[bytes]:
        """Complete lines (terminated by CR, LF or BEL), taken from buf."""
        out: list[bytes] = []
        while True:
            ks = [k for k in (buf.find(b"\r"), buf.find(b"\n"), buf.find(b"\x07")) if k >= 0]
            if not ks:
                if len(buf) > 256:  # no terminator in sight: garbage, dropped
                    buf.clear()
                return out
            k = min(ks)
            out.append(bytes(buf[:k]))
            del buf[: k + 1]

    def _send(self, s: socket.socket, data: bytes) -> bool:
        try:
            s.sendall(data)
            return True
        except OSError:
            return False

    def _drop(self, s: socket.socket) -> None:
        self.peers.pop(s, None)
        with contextlib.suppress(OSError):
            s.close()

    def _from_firmware(self) -> None:
        try:
            data = self.up.recv(65536)
        except OSError:
            data = b""
        if not data:
            self.upstream_closed = True
            for p in list(self.peers):
                self._drop(p)  # the peers see the bus go
            return
        self._up_buf += data
        for line in self._lines(self._up_buf):
            if line[:1] and line[0] in self._FRAME_CHARS:
                self.frames_from_firmware += 1
                for p in list(self.peers):
                    if not self._send(p, line + b"\r"):
                        self._drop(p)

    @staticmethod
    def _well_formed(line: bytes) -> bool:
        """A frame line with the id, length and data digits its letter announces (Lawicel:
        T/R/D/B 8 id digits, t/r/d/b 3; then one length digit and, for data frames, 2 per byte).
        A malformed one from a peer is dropped here, so that it reaches no other node."""
        n_id = 8 if line[:1] in (b"T", b"R", b"D", b"B") else 3
        head = line[1: 1 + n_id + 1]
        if len(head) != n_id + 1 or any(c not in b"0123456789abcdefABCDEF" for c in line[1:]):
            return False
        dlc = int(chr(line[n_id + 1]), 16)
        if line[:1] in (b"R", b"r"):
            return len(line) == n_id + 2 and dlc <= 8
        if line[:1] in (b"T", b"t"):
            return dlc <= 8 and len(line) == n_id + 2 + 2 * dlc
        return len(line) >= n_id + 2 and len(line) % 2 == n_id % 2  # FD: left to the firmware to refuse

    def _from_peer(self, s: socket.socket) -> None:
        try:
            data = s.recv(65536)
        except OSError:
            data = b""
        if not data:
            self._drop(s)
            return
        buf = self.peers[s]
        buf += data
        for line in self._lines(buf):
            if not line:
                continue  # python-can sends an empty line after a bit-rate command: no answer
            if line[0] in self._FRAME_CHARS:
                if not self._well_formed(line):
                    self.malformed_from_peers += 1
                    continue
                self.frames_from_peers += 1
                if not self.upstream_closed:
                    try:
                        self.up.sendall(line + b"\r")
                    except OSError:
                        self.upstream_closed = True
                for p in list(self.peers):
                    if p is not s and not self._send(p, line + b"\r"):
                        self._drop(p)
            elif not self._send(s, self._ANSWERS.get(line[0], b"\r")):
                self._drop(s)
                return

    def close(self) -> None:
        self._stop = True
        with contextlib.suppress(OSError):
            self._wake_w.send(b"x")
        self._thread.join(timeout=2.0)
        for s in [*self.peers, self.srv, self.up, self._wake_r, self._wake_w]:
            with contextlib.suppress(OSError):
                s.close()
        self.peers.clear()
