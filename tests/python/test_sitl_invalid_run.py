"""A HIL run whose vehicle another ground station disarms (or switches to
another mode) is invalid: hil_sim exits non-zero and names the reason in its
JSON instead of reporting a tracking "result"."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from sitl_harness import REPO, gcs, mavutil, wait_msg


# "mode" (another ground station switches to POSHOLD) is checked the same way; it costs another
# 10-25 s of set-up, so the suite runs the disarm only (-k mode runs both).
@pytest.mark.parametrize("action", ["disarm", pytest.param("mode", marks=pytest.mark.skipif(
    "not config.getoption('-k') or 'mode' not in config.getoption('-k')", reason="one case in make test"))])
def test_disarm_or_mode_switch_during_a_run_fails_it(tmp_path: Path, action: str) -> None:
    station = gcs("udpin:127.0.0.1:0")  # a ground station on hil_sim's --gcs link
    port = station.port.getsockname()[1]
    out = tmp_path / "run.json"
    run = subprocess.Popen([sys.executable, "-m", "hil_sim", "--target", "posix", "--scenario", "paper-none",
                            "--gcs", f"udpout:127.0.0.1:{port}", "--json", str(out), "--duration", "100"],
                           cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # the run is under way: the spiral runs, armed
        wait_msg(station, "AUVMPC_MPC_STATUS", timeout=60.0,
                 cond=lambda m: m.flags & 8 and m.flags & 4 and m.step > 20)
        if action == "disarm":
            station.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)
        else:
            station.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 16, 0, 0, 0, 0, 0)
        stdout, stderr = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
        station.close()
    assert run.returncode == 1, stdout + stderr
    doc = json.loads(out.read_text())
    assert doc["error_kind"] == "invalid_run"
    want = "disarmed" if action == "disarm" else "mode"
    assert want in doc["error"] and want in stderr
    assert 0 < doc["steps_done"] < 2000  # stopped at the event, not at the end of the 100 s
