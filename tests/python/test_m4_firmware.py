"""The firmware ELF (application + mps2-an386 port) boots under QEMU and
speaks MAVLink 2 on UART0: heartbeat of a submarine, the whole parameter
list. The closed loop itself runs in the PIL tests of hil_sim."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest

from test_m4_smoke import QEMU, ROOT, Board

FW_ELF = ROOT / "build" / "mps2-an386" / "auvmpc-fw.elf"

pytestmark = pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")


@pytest.fixture(scope="module")
def fw_elf() -> Path:
    subprocess.run(["make", "-s", "firmware"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    syms = subprocess.run(["arm-none-eabi-nm", str(FW_ELF)], check=True, capture_output=True, text=True).stdout
    if " auvmpc_app_init" not in syms:
        pytest.skip("the firmware ELF is still the smoke app (no firmware/app/app.c)")
    return FW_ELF


@pytest.fixture
def fw(fw_elf, tmp_path):
    b = Board(fw_elf, tmp_path)
    try:
        yield b
    finally:
        b.close()


def receive(board: Board, mav, want, timeout: float):
    """Parse UART0 until `want(msgs)` is true; returns every message seen."""
    seen = []
    sock = board.socks[0]
    deadline = time.monotonic() + timeout
    while not want(seen):
        left = deadline - time.monotonic()
        assert left > 0, f"timed out; saw {[m.get_type() for m in seen][-20:]}"
        sock.settimeout(min(left, 0.5))
        try:
            data = sock.recv(65536)
        except TimeoutError:
            continue
        assert data, "UART0 closed"
        assert b"AUVMPC-FAULT" not in data, data.decode(errors="replace")
        seen += [m for m in (mav.parse_buffer(data) or []) if m is not None]
    return seen


def test_firmware_heartbeat_and_parameters(fw):
    from pymavlink.dialects.v20 import common as mavlink2

    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    mav.robust_parsing = True
    msgs = receive(fw, mav, lambda s: any(m.get_type() == "HEARTBEAT" for m in s), timeout=20)
    hb = next(m for m in msgs if m.get_type() == "HEARTBEAT")
    assert hb.type == mavlink2.MAV_TYPE_SUBMARINE
    assert "auvmpc: mps2-an386 firmware up" in fw.console()

    fw.socks[0].sendall(mav.param_request_list_encode(hb.get_srcSystem(), hb.get_srcComponent()).pack(mav))

    def all_params(seen):
        values = [m for m in seen if m.get_type() == "PARAM_VALUE"]
        return bool(values) and len({m.param_index for m in values}) == values[0].param_count

    values = [m for m in receive(fw, mav, all_params, timeout=60) if m.get_type() == "PARAM_VALUE"]
    count = values[0].param_count
    assert count > 10
    assert {m.param_index for m in values} == set(range(count))
    names = {m.param_id for m in values}
    assert len(names) == count  # no duplicate names
