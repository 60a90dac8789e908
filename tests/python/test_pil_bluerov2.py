"""Processor-in-the-loop with the BlueROV2 Heavy preset: the float Cortex-M4F firmware under QEMU
(mps2-an386) keeps station in hil_sim's closed loop with every QP optimal and no held, fallback
or failsafe step (docs/mpc.md, "The float build: badly scaled and nearly singular Hessians").
Before the Cholesky's pivot test was made relative to each diagonal entry, the float inner QP of
this preset was not convex at most steps and the run ended in the navigation failsafe."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import pil_bench

ELF = ROOT / "build" / "mps2-an386" / "auvmpc-fw.elf"
QEMU = shutil.which("qemu-system-arm")

# AUVMPC_MPC_FLAGS: OUTER_HELD 1, INNER_HELD 2, FAILSAFE 16, STEP_ERROR 64, FALLBACK 256
BAD_FLAGS = 1 | 2 | 16 | 64 | 256


@pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")
def test_bluerov2_station_keeping_on_the_float_m4f(tmp_path):
    subprocess.run(["make", "-s", "firmware"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    out, tlog = tmp_path / "run.json", tmp_path / "run.tlog"
    r = subprocess.run([sys.executable, "-m", "hil_sim", "--target", "qemu", "--firmware", str(ELF),
                        "--scenario", "bluerov2-station", "--duration", "25", "--odometry-every", "2",
                        "--json", str(out), "--tlog", str(tlog)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["error"] is None, doc["error"]
    assert doc["config"]["target"] == "qemu"
    assert doc["steps_done"] >= 495  # 25 s of 0.05 s plant steps (the float32 ts may end one early)
    rows = [m for _, m in sorted(pil_bench.mpc_statuses(tlog).items())]
    assert len(rows) >= 245  # one AUVMPC_MPC_STATUS per 0.1 s control step
    assert all(m.outer_status == 0 and m.inner_status == 0 for m in rows), \
        {(m.outer_status, m.inner_status) for m in rows}
    assert not [m.step for m in rows if m.flags & BAD_FLAGS]
    pe = doc["metrics"]["position_error"]
    assert 0 < pe["mean"] < 1e-3 and pe["max"] < 2e-3, pe  # float SIL and PIL: about 0.2 mm
