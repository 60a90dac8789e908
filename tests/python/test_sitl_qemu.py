"""The SITL with the Cortex-M4F image under QEMU: the board has one MAVLink
UART, so hil_sim serves the ground stations and forwards whole frames of
each; two of them and the navigation feed at once, the state folder kept."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from sitl_harness import SitlProcess, gcs, wait_msg


@pytest.mark.skipif(shutil.which("qemu-system-arm") is None, reason="qemu-system-arm (make sysdeps)")
def test_sitl_on_the_m4_image_with_two_ground_stations(tmp_path: Path) -> None:
    sitl = SitlProcess(tmp_path / "state", speed=2.0, target="qemu")
    a = b = None
    try:
        sitl.out.expect(r"new state: origin", 60)
        a, b = gcs(sitl.url, sysid=250), gcs(sitl.url, sysid=251)
        assert a.wait_heartbeat(timeout=60) is not None and b.wait_heartbeat(timeout=60) is not None
        a.mav.param_request_read_send(1, 1, b"MIS_LOC_SCALE", -1)
        assert wait_msg(a, "PARAM_VALUE", cond=lambda m: m.param_id == "MIS_LOC_SCALE").param_value == 7
        a.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait_msg(a, "COMMAND_ACK", cond=lambda m: m.command == 400).result == 0
        b.mav.command_long_send(1, 1, 176, 0, 1, 4, 0, 0, 0, 0, 0)  # GUIDED from the other station
        assert wait_msg(b, "COMMAND_ACK", cond=lambda m: m.command == 176).result == 0
        assert wait_msg(a, "HEARTBEAT", cond=lambda m: m.get_srcSystem() == 1 and m.custom_mode == 4) is not None
        gp = wait_msg(b, "GLOBAL_POSITION_INT")
        assert abs(gp.lat - 464530000) < 100  # near the origin of the new state
        assert "failsafe" not in "".join(sitl.out.seen)
    finally:
        for c in (a, b):
            if c is not None:
                c.close()
        rc = sitl.stop()
    assert rc == 0
    assert (tmp_path / "state" / "board.storage").stat().st_size > 0
