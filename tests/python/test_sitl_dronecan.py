"""The firmware's DroneCAN node answers uavcan.protocol.GetNodeInfo, asked by
the dronecan package's own node over the firmware's SLCAN port (python-can
slcan on a socket): name, software version, unique id; the node id is the
CAN_NODE_ID parameter (after a restart)."""

from __future__ import annotations

import time
from pathlib import Path

import dronecan
import pytest
from fw_harness import FirmwareProcess, connect, wait_msg

pytestmark = pytest.mark.usefixtures("posix_fw")


def _node_info(fw: FirmwareProcess, target: int, timeout: float = 20.0):
    node = dronecan.make_node(f"socket://127.0.0.1:{fw.can_port}", node_id=100, bustype="slcan",
                              bitrate=1000000)
    # dronecan's python-can driver calls bus.flush_tx_buffer() after each send, which python-can's
    # slcan bus does not implement (NotImplementedError): a no-op here, nothing else is changed
    node.can_driver._bus.flush_tx_buffer = lambda: None
    got: list = []
    try:
        def answered(event):
            got.append(event)

        node.request(dronecan.uavcan.protocol.GetNodeInfo.Request(), target, answered, timeout=5.0)
        end = time.monotonic() + timeout
        while not got and time.monotonic() < end:
            node.spin(0.1)
    finally:
        node.close()
    assert got, "no GetNodeInfo answer"
    return got[0]


def test_get_node_info_and_the_node_id_parameter(tmp_path: Path) -> None:
    storage = tmp_path / "n.storage"
    fw = FirmwareProcess(storage)
    try:
        ev = _node_info(fw, 10)
        assert ev is not None and ev.response is not None, "the request timed out"
        r = ev.response
        assert ev.transfer.source_node_id == 10
        assert bytes(r.name).decode() == "org.auvmpc.fw"
        assert (r.software_version.major, r.software_version.minor) == (0, 1)
        uid = bytes(r.hardware_version.unique_id)
        assert len(uid) == 16 and any(uid)  # POSIX: a hash of the storage path
        assert r.status.mode == dronecan.uavcan.protocol.NodeStatus().MODE_OPERATIONAL
        # the node id is a parameter (taken at the next start)
        c = connect(fw)
        c.mav.param_set_send(1, 1, b"CAN_NODE_ID", 42, 9)
        assert wait_msg(c, "PARAM_VALUE", cond=lambda m: m.param_id == "CAN_NODE_ID").param_value == 42
        c.close()
    finally:
        assert fw.stop() == 0
    fw = FirmwareProcess(storage)
    try:
        ev = _node_info(fw, 42)
        assert ev.response is not None and ev.transfer.source_node_id == 42
        assert bytes(ev.response.hardware_version.unique_id) == uid  # same state, same id
    finally:
        assert fw.stop() == 0
