"""DroneCAN through the STM32 bxCAN driver, decoded by the `dronecan` package.

build/stm32drv/bxcan_dc_frames (tests/c/bxcan_dc_frames.c, `make stm32drv-dc`)
runs the driver (firmware/drivers/stm32/bxcan.c) on the register-level bxCAN
model (tests/c/bxcan_model.c): node 10, the thruster controller with the
DroneCAN hardware filters, sends a RawCommand and a NodeStatus built by the
firmware's DroneCAN code and answers a GetNodeInfo request; node 20 (an ESC)
sends an esc.Status, a RawCommand, a NodeStatus and GetNodeInfo requests to
node 10 and to node 11. Every frame on the modelled bus is decoded here with
the package; what node 10's driver delivered is checked against the filter
set; the frames equal those the package itself makes for the same transfers.
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass

import dronecan
import pytest
from dronecan import transport
from hypothesis import given, settings
from hypothesis import strategies as st

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.path.join(ROOT, "build", "stm32drv", "bxcan_dc_frames")
OUR, ESC = 10, 20

RAW = dronecan.uavcan.equipment.esc.RawCommand
STATUS = dronecan.uavcan.equipment.esc.Status
NODE_STATUS = dronecan.uavcan.protocol.NodeStatus


@pytest.fixture(scope="module", autouse=True)
def program() -> None:
    r = subprocess.run(["make", "-s", "stm32drv-dc"], cwd=ROOT, capture_output=True, text=True, timeout=600,
                       check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert os.access(BIN, os.X_OK)


@dataclass
class Run:
    bus: list[tuple[int, int, bytes]]   # sender index, id, data
    rx: list[tuple[int, int, bytes]]    # fifo, id, data
    transfers: list[tuple[int, int, int, int]]
    stats: dict[str, int]


def run(cmds: list[int], uptime: int) -> Run:
    r = subprocess.run([BIN, ",".join(str(c) for c in cmds), str(uptime)], capture_output=True, text=True,
                       timeout=60, check=False)
    assert r.returncode == 0, r.stderr
    out = Run([], [], [], {})
    for line in r.stdout.splitlines():
        f = line.split()
        if f[0] in ("bus", "rx"):
            (out.bus if f[0] == "bus" else out.rx).append((int(f[1]), int(f[2], 16), bytes.fromhex(f[3])))
        elif f[0] == "transfer":
            out.transfers.append(tuple(int(x) for x in f[1:]))  # type: ignore[arg-type]
        elif f[0] == "stats":
            out.stats[f[1]] = int(f[2])
    return out


def transfers(frames: list[tuple[int, int, bytes]]) -> list[transport.Transfer]:
    """Group the bus frames per identifier (start to end bit) and decode each transfer with the package."""
    open_: dict[int, list[transport.Frame]] = {}
    done = []
    for _sender, ident, data in frames:
        tail = data[-1]
        if tail & 0x80:
            open_[ident] = []
        open_[ident].append(transport.Frame(ident, data))
        if tail & 0x40:
            t = transport.Transfer()
            t.from_frames(open_.pop(ident))
            done.append(t)
    assert not open_, f"transfers left incomplete on the bus: {sorted(open_)}"
    return done


def find(ts: list[transport.Transfer], dtid: int, source: int, service: bool = False) -> list[transport.Transfer]:
    return [t for t in ts if t.data_type_id == dtid and t.source_node_id == source and t.service_not_message == service]


def passes_filters(ident: int) -> bool:
    """The node's hardware filter set, from the DroneCAN id layout (docs/dronecan.md)."""
    if ident & 0x80:  # service: type(8) | request | dest(7)
        return (ident >> 16) & 0xFF == 1 and bool(ident & 0x8000) and (ident >> 8) & 0x7F == OUR
    return (ident >> 8) & 0xFFFF in (1034, 341)


@settings(max_examples=15, deadline=None)
@given(cmds=st.lists(st.integers(-8192, 8191), min_size=1, max_size=20), uptime=st.integers(0, 2**32 - 1))
def test_frames_decode_with_dronecan(cmds: list[int], uptime: int) -> None:
    r = run(cmds, uptime)
    ts = transfers(r.bus)
    raw = find(ts, 1030, OUR)
    assert len(raw) == 1 and list(raw[0].payload.cmd) == cmds
    # the frames on the bus are the package's own frames of that transfer
    ref = transport.Transfer(transfer_id=0, source_node_id=OUR, payload=RAW(cmd=cmds),
                             transfer_priority=raw[0].transfer_priority)
    ours = [(i, d) for s, i, d in r.bus if s == 0 and i == raw[0].message_id]
    assert ours == [(f.message_id, bytes(f.bytes)) for f in ref.to_frames()]
    ns = find(ts, 341, OUR)
    assert len(ns) == 1
    assert ns[0].payload.uptime_sec == uptime and ns[0].payload.vendor_specific_status_code == 0x1234
    info = find(ts, 1, OUR, service=True)
    assert len(info) == 1 and not info[0].request_not_response
    assert info[0].dest_node_id == ESC and info[0].transfer_id == 5
    p = info[0].payload
    assert p.name.decode() == "org.auvmpc.thruster"
    assert (p.software_version.major, p.software_version.minor) == (1, 2)
    assert (p.hardware_version.major, p.hardware_version.minor) == (3, 4)
    assert p.status.uptime_sec == uptime


def test_esc_status_and_filters() -> None:
    r = run([0, 100, -100], 7)
    ts = transfers(r.bus)
    esc = find(ts, 1034, ESC)
    assert len(esc) == 1
    e = esc[0].payload
    assert (e.esc_index, e.rpm, e.power_rating_pct, e.error_count) == (3, -1234, 40, 7)
    assert e.voltage == pytest.approx(15.5) and e.current == pytest.approx(1.5) and e.temperature == pytest.approx(300)
    assert len(find(ts, 1030, ESC)) == 1                      # on the bus ...
    requests = find(ts, 1, ESC, service=True)
    assert sorted(t.dest_node_id for t in requests) == [OUR, OUR + 1]
    # ... but node 10's driver delivered exactly the frames its filters pass
    from_esc = [(i, d) for s, i, d in r.bus if s == 1]
    assert [(i, d) for _f, i, d in r.rx] == [(i, d) for i, d in from_esc if passes_filters(i)]
    assert len(r.rx) == 5  # esc.Status: 3 frames, NodeStatus: 1, GetNodeInfo request to 10: 1
    assert {(f, (i >> 8) & 0xFFFF) for f, i, _d in r.rx if not i & 0x80} == {(0, 1034), (1, 341)}
    assert all(f == 1 for f, i, _d in r.rx if i & 0x80)
    # node 10 reassembled them with the firmware's receiver and answered the request
    assert sorted(r.transfers) == sorted([(1034, 0, ESC, 0), (341, 0, ESC, 0), (1, 1, ESC, 5)])
    assert r.stats["rx_frames"] == 5
    assert r.stats["tx_sent"] == sum(1 for s, _i, _d in r.bus if s == 0)
    assert r.stats["tec"] == 0


def test_bad_argument_is_refused() -> None:
    r = subprocess.run([BIN, "1,2,nine", "3"], capture_output=True, text=True, timeout=60, check=False)
    assert r.returncode == 2
    assert "argv[1]" in r.stderr and "1,2,nine" in r.stderr
