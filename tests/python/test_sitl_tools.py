"""Tools on a telemetry log: the monitor replays a .tlog read-only, and with
the dialect installed into the venv (`make sitl-dialect`, part of `make
test`) mavlogdump.py decodes the project's messages by name."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest
from sitl_harness import BIN, REPO

MAVLOGDUMP = BIN / "mavlogdump.py"


@pytest.fixture(scope="module")
def tlog(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tlog") / "run.tlog"
    r = subprocess.run([sys.executable, "-m", "hil_sim", "--target", "posix", "--scenario", "paper-none",
                        "--duration", "4", "--tlog", str(out)], cwd=REPO, capture_output=True, text=True,
                       timeout=180, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert out.stat().st_size > 0
    return out


def test_monitor_replays_a_tlog_read_only(tlog: Path) -> None:
    before = hashlib.sha256(tlog.read_bytes()).hexdigest()
    mtime = tlog.stat().st_mtime_ns
    for extra in (["--once"], []):
        r = subprocess.run([sys.executable, "-m", "auvmpc", "monitor", "--connect", str(tlog), *extra],
                           capture_output=True, text=True, timeout=60, check=False)
        assert r.returncode == 0, r.stderr
        # the view of the end of the log: the spiral was started, the MPC reported
        assert "tracking error" in r.stdout and "trajectory started: spiral" in r.stdout
        assert "Traceback" not in r.stderr
    assert hashlib.sha256(tlog.read_bytes()).hexdigest() == before  # nothing written into the log
    assert tlog.stat().st_mtime_ns == mtime


def test_monitor_replay_of_a_log_without_the_vehicle_says_so(tmp_path: Path) -> None:
    empty = tmp_path / "empty.tlog"
    empty.write_bytes(b"")
    r = subprocess.run([sys.executable, "-m", "auvmpc", "monitor", "--connect", str(empty), "--once"],
                       capture_output=True, text=True, timeout=60, check=False)
    assert r.returncode == 1 and "holds no MAVLink message" in r.stderr and "Traceback" not in r.stderr
    assert empty.read_bytes() == b""


def test_mavlogdump_decodes_the_dialect_installed_in_the_venv(tlog: Path) -> None:
    subprocess.run(["make", "-s", "sitl-dialect"], cwd=REPO, check=True, capture_output=True)
    env = dict(os.environ, MAVLINK20="1")
    r = subprocess.run([sys.executable, str(MAVLOGDUMP), "--dialect", "auvmpc", "--types",
                        "AUVMPC_MPC_STATUS,AUVMPC_LINK_STATS", str(tlog)],
                       capture_output=True, text=True, timeout=60, check=False, env=env)
    assert r.returncode == 0, r.stderr
    assert "AUVMPC_MPC_STATUS {" in r.stdout and "outer_status" in r.stdout
    # without the dialect the same messages are unknown to it (what the install fixes)
    r = subprocess.run([sys.executable, str(MAVLOGDUMP), str(tlog)], capture_output=True, text=True, timeout=60,
                       check=False, env=env)
    assert "UNKNOWN_42200" in r.stdout and "AUVMPC_MPC_STATUS {" not in r.stdout
