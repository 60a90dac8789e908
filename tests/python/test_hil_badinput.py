"""Bad CAN input both ways.

* To the firmware: malformed SLCAN lines, CAN frames of the wrong type, DroneCAN
  transfers with a bad CRC, toggle or order, an esc.Status for an ESC that is
  not ours; then normal traffic. The firmware keeps commanding the thrusters,
  takes the good esc.Status into its telemetry, and counts every drop.
* From the "firmware": a line python-can cannot parse, a frame of the wrong
  type, a bad transfer, a closed connection -> hil_sim's CAN endpoint raises a
  HilError naming what and where. The firmware cannot be made to send these,
  so a small TCP server plays its SLCAN end here.
"""

from __future__ import annotations

import re
import signal
import socket
import threading

import can
import dronecan
import numpy as np
import pytest
from dronecan import transport

from hil_sim import HilConfig, HilError
from hil_sim.canbus import ESC_STATUS, FIRMWARE_NODE, RAW_COMMAND, CanEndpoint
from hil_sim.firmware import find_posix_firmware
from hil_sim.runner import _Link

ETA0 = np.array([0.0, 5.0, 0.0, 0.0, 0.0])
NU0 = np.zeros(5)
BAD_RPM = 1111  # what no accepted esc.Status carries


def _frames(msg, node: int, tid: int) -> list[transport.Frame]:
    t = transport.Transfer(transfer_id=tid, source_node_id=node, payload=msg, transfer_priority=16)
    return t.to_frames()


def _send(link: _Link, frames) -> None:
    for f in frames:
        link.can.send_raw(f.message_id, bytes(f.bytes))


def _esc(index: int, rpm: int, volts: float = 15.5, amps: float = 3.25):
    return ESC_STATUS(error_count=0, voltage=volts, current=amps, temperature=300.0, rpm=rpm,
                      power_rating_pct=10, esc_index=index)


def _counters(text: str) -> dict[str, int]:
    out: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"auvmpc-fw: (can|slcan|dronecan) (.*)", line)
        if m:
            words = m.group(2).split()
            for k, v in zip(words[::2], words[1::2]):
                out[f"{m.group(1)}.{k}"] = int(v)
    return out


def test_firmware_survives_bad_can_input_and_keeps_commanding() -> None:
    link = _Link(HilConfig(firmware=str(find_posix_firmware())))
    try:
        link.odometry(1, ETA0, NU0)
        assert link.can.wait_raw_command(2.0, None, link.alive) == [0] * 8  # disarmed
        assert link.mav.command(400, 1.0, alive=link.alive) == 0  # arm
        assert link.mav.command(300, alive=link.alive) == 0  # start the spiral
        link.odometry(600_000, ETA0, NU0)  # past the 0.5 s step after the one at 1 us
        before = link.can.wait_raw_command(2.0, 1, link.alive)
        assert max(abs(c) for c in before) > 500  # 5 m off the spiral: a strong command

        # malformed SLCAN lines, standard / remote / unknown commands
        for line in (b"T1234\r", b"TZZZZZZZZ1AA\r", b"T0000000191122334455667788991\r",
                     b"T" + b"0" * 300 + b"\r", b"\xff\xfe\x01\r", b"q\r",
                     b"t12381122334455667788\r", b"R0000000100\r"):
            link.can.send_line(line)
        # frames of the wrong type through python-can: standard id, remote
        link.can.send_raw(0x123, b"\x01\x02\x03", extended=False)
        link.can.bus.send(can.Message(arbitration_id=0x1234567, is_extended_id=True, is_remote_frame=True, dlc=0))
        # DroneCAN transfers of an esc.Status (3 frames) gone wrong
        bad_crc = _frames(_esc(3, BAD_RPM), 23, 1)
        bad_crc[0].bytes[0] ^= 0x01
        _send(link, bad_crc)
        bad_toggle = _frames(_esc(3, BAD_RPM), 23, 2)
        bad_toggle[1].bytes[-1] ^= 0x20
        _send(link, bad_toggle)
        bad_order = _frames(_esc(3, BAD_RPM), 23, 3)
        _send(link, [bad_order[0], bad_order[2], bad_order[1]])
        _send(link, _frames(_esc(3, BAD_RPM), 23, 4)[1:2])  # a continuation without a start
        _send(link, _frames(_esc(12, BAD_RPM), 23, 5))  # an ESC index the vehicle does not have
        # a well-formed transfer of a type the firmware does not take
        _send(link, _frames(dronecan.uavcan.equipment.esc.RPMCommand(rpm=[BAD_RPM] * 4), 23, 6))

        # then normal traffic
        link.can.publish(_esc(3, 2345), 23, 16)
        link.odometry(1_200_000, ETA0, NU0)
        after = link.can.wait_raw_command(2.0, 2, link.alive)
        assert max(abs(c) for c in after) > 500
        assert link.can.stats.as_dict()["raw_command_tid_gaps"] == 0
        m = link.mav.wait(lambda m: m.get_type() == "AUVMPC_ESC_STATUS" and m.index == 0 and m.rpm[3] == 2345,
                          3.0, "AUVMPC_ESC_STATUS with the good esc.Status", link.alive)
        assert (m.voltage[3], m.current[3]) == (15.5, 3.25)  # float16-exact values, decoded right
        assert all(BAD_RPM not in e.rpm for e in link.mav.esc_status)
    finally:
        proc = link.target.proc
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=10)
        link.close()
    assert proc.returncode == 0, out  # it survived all of it and stopped in order
    c = _counters(out)
    assert c["slcan.malformed"] + c["slcan.overflow"] >= 4, c
    assert c["slcan.rejected_std"] >= 2 and c["slcan.rejected"] >= 2, c
    assert c["dronecan.bad_crc"] >= 1 and c["dronecan.bad_toggle"] >= 1, c
    assert c["dronecan.bad_order"] >= 2, c
    assert c["can.esc_status_bad"] == 1 and c["can.esc_status_rx"] == 1, c
    assert c["can.raw_commands"] >= 3 and c["can.overflow"] == 0, c


# ------------------------------------------------------- hil_sim's side of it


class FakeSlcanPeer:
    """A TCP server that accepts one python-can slcan client and sends it the given bytes."""

    def __init__(self, payload: bytes, close_after: bool = False):
        self.srv = socket.socket()
        self.srv.bind(("127.0.0.1", 0))
        self.srv.listen(1)
        self.port = self.srv.getsockname()[1]
        self.payload, self.close_after = payload, close_after
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()
        self.conn = None

    def _serve(self) -> None:
        self.conn, _ = self.srv.accept()
        self.conn.settimeout(2.0)
        got = b""
        try:
            while b"O\r" not in got:  # python-can opens the channel: "S8\r" then "O\r"
                chunk = self.conn.recv(64)
                if not chunk:
                    break
                got += chunk
        except OSError:
            pass
        self.conn.sendall(self.payload)
        if self.close_after:
            self.conn.close()

    def close(self) -> None:
        self.thread.join(timeout=5)
        for s in (self.conn, self.srv):
            if s is not None:
                s.close()


def _slcan_line(frame: transport.Frame) -> bytes:
    return f"T{frame.message_id:08X}{len(frame.bytes)}{bytes(frame.bytes).hex().upper()}\r".encode()


def _raw_command_frames(tid: int = 0) -> list[transport.Frame]:
    return _frames(RAW_COMMAND(cmd=[100, -100, 0, 0, 50, 50, -50, -50]), FIRMWARE_NODE, tid)


def test_fake_peer_good_raw_command_is_read() -> None:
    """The control case: the fake peer's framing is right, so the failures below are the bad input's."""
    peer = FakeSlcanPeer(b"".join(_slcan_line(f) for f in _raw_command_frames()))
    ep = CanEndpoint(peer.port)
    try:
        assert ep.wait_raw_command(2.0, 7) == [100, -100, 0, 0, 50, 50, -50, -50]
    finally:
        ep.close()
        peer.close()


def _bad_crc_raw_command() -> bytes:
    fr = _raw_command_frames()
    assert len(fr) > 1
    fr[0].bytes[0] ^= 0xFF
    return b"".join(_slcan_line(f) for f in fr)


def _other_type() -> bytes:
    fr = _frames(dronecan.uavcan.equipment.esc.RPMCommand(rpm=[1, 2]), FIRMWARE_NODE, 0)
    return b"".join(_slcan_line(f) for f in fr)


@pytest.mark.parametrize("payload, kind, words", [
    (b"TZZZZZZZZ3AABBCC\r", "malformed_slcan", "malformed SLCAN line"),
    (b"T0000ABCD8AABB\r", "malformed_slcan", "announces 8 data bytes and carries 2"),
    (b"T0000ABCD1\xffA\r", "malformed_slcan", "malformed SLCAN line"),
    (b"t1233AABBCC\r", "wrong_frame", "standard frame"),
    (b"R0000ABCD0\r", "wrong_frame", "remote frame"),
    (_bad_crc_raw_command(), "bad_transfer", "bad DroneCAN transfer"),
    (_other_type(), "wrong_frame", "unexpected DroneCAN data type"),
])
def test_hil_sim_stops_on_bad_frames_from_the_firmware(payload: bytes, kind: str, words: str) -> None:
    peer = FakeSlcanPeer(payload)
    ep = CanEndpoint(peer.port)
    try:
        with pytest.raises(HilError) as exc:
            ep.wait_raw_command(1.0, 42)
    finally:
        ep.close()
        peer.close()
    assert exc.value.kind == kind
    assert exc.value.step == 42
    assert words in str(exc.value) and "step 42" in str(exc.value)


def test_hil_sim_stops_on_a_closed_can_connection() -> None:
    peer = FakeSlcanPeer(b"", close_after=True)
    ep = CanEndpoint(peer.port)
    try:
        with pytest.raises(HilError) as exc:
            ep.wait_raw_command(2.0, 3)
    finally:
        ep.close()
        peer.close()
    assert exc.value.kind == "connection"
    assert "dropped at step 3" in str(exc.value)
