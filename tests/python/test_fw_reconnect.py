"""The POSIX firmware's byte streams across peers (a client that dies mid-frame, a missing peer), black box.

- A MAVLink client that dies 6 bytes into a frame, or an SLCAN client that dies half a line in,
  used to take the next client's first request with it, 10 of 10 times: the port now resets the
  stream's parser when a new client connects (tested 10 times each).
- With no CAN peer, RawCommands were counted as sent: hal_write now reports them as not sent.
- Disarmed, zero RawCommands go out again every MPC_TS without any ODOMETRY, so that an ESC that
  missed one still hears zero.

Every wait is for an event with a generous deadline; ports and storage are the test's own.
"""

from __future__ import annotations

import re
import socket
import time
from pathlib import Path

from fw_harness import NAN21, FirmwareProcess, mavlink

DEADLINE = 10.0  # s, for any one event (a loaded machine)


def _o_answered(data: bytes) -> bool:
    """The answer to SLCAN's O, a bare CR (an empty line), is in data. The firmware's own frames
    (the disarmed zero RawCommands, repeated from boot on) may come before it: "T...\\r\\r"."""
    return data.startswith(b"\r") or b"\r\r" in data


def _packer():
    return mavlink.MAVLink(None, srcSystem=255, srcComponent=190)


def _recv_until(sock: socket.socket, pred, what: str) -> bytes:
    """Bytes from sock until pred(all bytes so far) holds; fails after DEADLINE."""
    got = b""
    end = time.monotonic() + DEADLINE
    while not pred(got):
        left = end - time.monotonic()
        assert left > 0, f"{what}: not seen within {DEADLINE} s (got {len(got)} bytes)"
        sock.settimeout(left)
        try:
            chunk = sock.recv(65536)
        except TimeoutError:
            continue
        assert chunk, f"{what}: the firmware closed the connection"
        got += chunk
    return got


def _param_value_named(name: bytes):
    dec = _packer()

    def pred(data: bytes) -> bool:
        try:
            msgs = dec.parse_buffer(data) or []
        except mavlink.MAVError:
            return False
        return any(m.get_type() == "PARAM_VALUE" and m.param_id == name.decode() for m in msgs)

    return pred


def test_mavlink_client_dying_mid_frame_does_not_eat_the_next_request(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    try:
        m = _packer()
        request = m.param_request_read_encode(1, 1, b"MPC_TS", -1).pack(m)
        for _ in range(10):
            with socket.create_connection(("127.0.0.1", fw.mavlink_port), timeout=DEADLINE) as dying:
                dying.sendall(request[:6])
            with socket.create_connection(("127.0.0.1", fw.mavlink_port), timeout=DEADLINE) as client:
                # the firmware accepts the new client only after the old one's 6 bytes: they are in
                # its parser (or its socket buffer) when the request arrives
                client.sendall(request)
                _recv_until(client, _param_value_named(b"MPC_TS"), "PARAM_VALUE MPC_TS for the new client")
    finally:
        assert fw.stop() == 0


def test_slcan_client_dying_mid_line_does_not_eat_the_next_line(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    try:
        for _ in range(10):
            with socket.create_connection(("127.0.0.1", fw.can_port), timeout=DEADLINE) as dying:
                dying.sendall(b"O\r")
                _recv_until(dying, _o_answered, "the answer to O")
                dying.sendall(b"T0000")
            with socket.create_connection(("127.0.0.1", fw.can_port), timeout=DEADLINE) as client:
                client.sendall(b"V\r")
                got = _recv_until(client, lambda b: b"V0100\r" in b or b"\a" in b, "the answer to V")
                assert b"V0100\r" in got and b"\a" not in got, got
    finally:
        assert fw.stop() == 0


def _counters(out: str) -> dict[str, int]:
    c: dict[str, int] = {}
    for line in out.splitlines():
        mm = re.match(r"auvmpc-fw: (can|slcan|dronecan) (.*)", line)
        if mm:
            w = mm.group(2).split()
            c.update({f"{mm.group(1)}.{k}": int(v) for k, v in zip(w[::2], w[1::2])})
    return c


def _odometry(m, t_us: int) -> bytes:
    return m.odometry_encode(t_us, 1, 12, 0.0, 5.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                             NAN21, NAN21, 0, 0, 100).pack(m)


def test_raw_commands_without_a_can_peer_are_not_counted_as_sent(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    m = _packer()
    with socket.create_connection(("127.0.0.1", fw.mavlink_port), timeout=DEADLINE) as mav:
        for k in range(3):
            mav.sendall(_odometry(m, 1 + k * 50_000))
        # the three were taken when the firmware's link counters say so
        dec = _packer()

        def three_accepted(data: bytes) -> bool:
            mav.sendall(m.command_long_encode(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                              mavlink.MAVLINK_MSG_ID_AUVMPC_LINK_STATS, 0, 0, 0, 0, 0, 0).pack(m))
            msgs = dec.parse_buffer(data) or []
            return any(x.get_type() == "AUVMPC_LINK_STATS" and x.odometry_received == 3 for x in msgs)

        _recv_until(mav, three_accepted, "AUVMPC_LINK_STATS with 3 ODOMETRY")
    assert fw.stop() == 0
    c = _counters(fw.proc.stdout.read())
    assert c["can.raw_commands"] == 0, c
    assert c["can.overflow"] >= 3, c  # the three answers (and the shutdown's zero) not sent


def _raw_command_ends(data: bytes) -> list[bytes]:
    """The last frame of every RawCommand (data type 1030) in SLCAN text: its data bytes."""
    out = []
    for line in data.split(b"\r"):
        if line.startswith(b"T") and len(line) >= 10:
            can_id = int(line[1:9], 16)
            if (can_id >> 8) & 0xFFFF == 1030 and not can_id & 0x80:
                payload = bytes.fromhex(line[10:].decode())
                if payload and payload[-1] & 0x40:
                    out.append(payload)
    return out


def _raw_command_payloads(data: bytes) -> list[bytes]:
    """The command bytes of every complete RawCommand (3 frames: CRC + 5, 7, 2 bytes)."""
    frames = []
    for line in data.split(b"\r"):
        if line.startswith(b"T") and len(line) >= 10 and (int(line[1:9], 16) >> 8) & 0xFFFF == 1030:
            frames.append(bytes.fromhex(line[10:].decode()))
    out, cur = [], b""
    for f in frames:
        body, tail = f[:-1], f[-1]
        cur = body[2:] if tail & 0x80 else cur + body
        if tail & 0x40:
            out.append(cur)
    return out


def test_disarmed_zero_is_repeated_every_ts_without_odometry(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    try:
        m = _packer()
        with socket.create_connection(("127.0.0.1", fw.can_port), timeout=DEADLINE) as can, \
                socket.create_connection(("127.0.0.1", fw.mavlink_port), timeout=DEADLINE) as mav:
            can.sendall(b"O\r")
            _recv_until(can, _o_answered, "the answer to O")
            mav.sendall(_odometry(m, 1))  # one command answers it; then nothing more is sent to the firmware
            t0 = time.monotonic()
            got = _recv_until(can, lambda b: len(_raw_command_ends(b)) >= 4, "four RawCommands")
            elapsed = time.monotonic() - t0
            cmds = _raw_command_payloads(got)
            assert len(cmds) >= 4
            assert all(c == bytes(14) for c in cmds), cmds  # eight zero commands, 14 bits each
            # The answer, then repeats at MPC_TS = 0.5 s on the firmware's clock: four commands
            # take at least two intervals after the first (a repeat due just before the ODOMETRY
            # can be the first), not a flood.
            assert elapsed >= 0.9
    finally:
        assert fw.stop() == 0
