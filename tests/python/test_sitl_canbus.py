"""The SITL's CAN side is a bus several nodes can join (hil_sim.canbus.SlcanHub),
its port printed at start.

The hub alone, against a stand-in for the firmware's SLCAN stream (a TCP
server of this test): frames go from every peer to the firmware and to the
other peers, the firmware's frames to every peer, adapter commands are
answered by the hub and never reach the firmware, malformed lines are
dropped. Then the real SITL with two nodes of the dronecan package on its
printed port: both hear the firmware and the ESCs, one asks the firmware for
its node info, and the SITL runs on after they leave."""

from __future__ import annotations

import socket
import time
from pathlib import Path

import dronecan
import pytest
from sitl_harness import SitlProcess, gcs, wait_msg

from hil_sim.canbus import SlcanHub


def _recv_until(sock: socket.socket, want: bytes, timeout: float = 10.0) -> bytes:
    sock.settimeout(0.2)
    got = b""
    end = time.monotonic() + timeout
    while want not in got and time.monotonic() < end:
        try:
            data = sock.recv(4096)
        except TimeoutError:
            continue
        if not data:
            break
        got += data
    return got


def test_the_hub_forwards_frames_among_peers_and_keeps_commands_local() -> None:
    fw = socket.socket()
    fw.bind(("127.0.0.1", 0))
    fw.listen(1)
    hub = SlcanHub(fw.getsockname()[1], 0)
    up, _ = fw.accept()
    try:
        assert _recv_until(up, b"O\r").endswith(b"C\rS8\rO\r")  # the hub opened the firmware's channel once
        a = socket.create_connection(("127.0.0.1", hub.port))
        b = socket.create_connection(("127.0.0.1", hub.port))
        # python-can's slcan open sequence: answered by the hub, not forwarded
        a.sendall(b"C\rS8\r\rO\rV\r")
        assert _recv_until(a, b"V0100\r") == b"\r\r\rV0100\r"
        # a peer's frame: to the firmware and to the other peer, not back to the sender
        frame = b"T0C01040A2" + b"11" * 2 + b"\r"
        a.sendall(frame)
        assert _recv_until(up, frame).endswith(frame)
        assert _recv_until(b, frame) == frame
        # the firmware's frame (and its answers to frames, dropped): to every peer
        up.sendall(b"Z\r\rT1004010A11223344556677C0\r")
        for peer in (a, b):
            assert _recv_until(peer, b"C0\r") == b"T1004010A11223344556677C0\r"
        # a malformed frame line reaches nobody; the firmware never sees a peer's command
        b.sendall(b"T123\rTzz\rC\r")
        assert _recv_until(b, b"\r") == b"\r"  # the C, answered locally
        a.sendall(b"t1232AABB\r")
        assert _recv_until(up, b"AABB\r").endswith(b"t1232AABB\r")
        assert _recv_until(b, b"AABB\r") == b"t1232AABB\r"
        assert hub.malformed_from_peers == 2 and hub.frames_from_peers == 2
        # a peer that leaves is dropped alone
        a.close()
        up.sendall(b"T1004010A1C1\r")
        assert _recv_until(b, b"1C1\r") == b"T1004010A1C1\r"
        b.close()
    finally:
        hub.close()
        up.close()
        fw.close()


def _node(port: int, node_id: int):
    node = dronecan.make_node(f"socket://127.0.0.1:{port}", node_id=node_id, bustype="slcan", bitrate=1000000)
    # python-can's slcan bus has no flush_tx_buffer (dronecan calls it after each send): a no-op
    node.can_driver._bus.flush_tx_buffer = lambda: None
    return node


@pytest.mark.usefixtures("posix_fw")
def test_two_dronecan_nodes_join_the_sitl_bus(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=2.0)
    nodes = []
    try:
        assert sitl.can_port > 0
        nodes = [_node(sitl.can_port, 100), _node(sitl.can_port, 101)]
        heard: list[dict[int, set[str]]] = [{}, {}]
        for k, node in enumerate(nodes):
            for dtype in (dronecan.uavcan.protocol.NodeStatus, dronecan.uavcan.equipment.esc.Status,
                          dronecan.uavcan.equipment.esc.RawCommand):
                node.add_handler(dtype, lambda ev, k=k: heard[k].setdefault(
                    ev.transfer.source_node_id, set()).add(dronecan.get_dronecan_data_type(ev.message).full_name))
        answers: list = []
        nodes[0].request(dronecan.uavcan.protocol.GetNodeInfo.Request(), 10, answers.append, timeout=30.0)
        end = time.monotonic() + 60.0

        def done() -> bool:
            return (bool(answers) and all(10 in h and 20 in h and 101 - k in h for k, h in enumerate(heard)))

        while not done() and time.monotonic() < end:
            for node in nodes:
                node.spin(0.05)
        assert answers and answers[0] is not None and answers[0].response is not None, "no GetNodeInfo answer"
        assert bytes(answers[0].response.name).decode() == "org.auvmpc.fw"
        for k, h in enumerate(heard):
            assert "uavcan.equipment.esc.RawCommand" in h.get(10, set()), h  # the firmware's commands
            assert "uavcan.protocol.NodeStatus" in h.get(10, set()), h
            assert "uavcan.equipment.esc.Status" in h.get(20, set()), h  # the simulated ESCs
            assert "uavcan.protocol.NodeStatus" in h.get(101 - k, set()), h  # the other tool node
        for node in nodes:
            node.close()
        nodes = []
        # the SITL runs on: the firmware still answers on MAVLink, nothing dropped
        c = gcs(sitl.url)
        try:
            t0 = wait_msg(c, "ATTITUDE", timeout=20).time_boot_ms
            assert wait_msg(c, "ATTITUDE", cond=lambda m: m.time_boot_ms > t0 + 1000, timeout=20)
        finally:
            c.close()
        assert sitl.proc.poll() is None
    finally:
        for node in nodes:
            node.close()
        rc = sitl.stop()
    out = "".join(sitl.out.seen) + sitl.out.drain()
    assert "dropped" not in out, out[-2000:]
    assert rc == 0, out[-2000:]
