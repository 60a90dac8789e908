"""The black-box firmware tests against the POSIX firmware built with clang's AddressSanitizer and
UBSan with float-cast-overflow (build/san/auvmpc-fw, `make san-fw`; no recovery: a finding aborts the
process, and the test then fails on its exit status and shows the report). The application, its
parameters, signing, missions, bad input (a hypothesis fuzz of random streams) and the CAN link's
counters, as tests/python/test_fw_*.py run them on the shipped build.
"""

from __future__ import annotations

import importlib
import inspect
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SAN_FW = ROOT / "build" / "san" / "auvmpc-fw"

CASES = [
    ("test_fw_params", "test_set_and_read_back"),
    ("test_fw_params", "test_out_of_range_wrong_type_and_inconsistent_sets_are_refused"),
    ("test_fw_signing", "test_signing_accepts_signed_and_refuses_the_rest"),
    ("test_fw_control", "test_arm_start_odometry_runs_steps_with_finite_tau"),
    ("test_fw_control", "test_failsafe_on_lost_navigation_and_recovery"),
    ("test_fw_control", "test_navigation_clock_going_back_restarts_the_schedule"),
    ("test_fw_mission", "test_mission_is_flown_with_current_and_reached"),
    ("test_fw_badinput", "test_random_bytes_truncated_frames_bad_crc_and_unknown_ids"),
    ("test_fw_badinput", "test_bad_odometry_is_dropped_and_counted"),
    ("test_fw_reconnect", "test_slcan_client_dying_mid_line_does_not_eat_the_next_line"),
]


@pytest.fixture(scope="module")
def san_fw() -> Path:
    r = subprocess.run(["make", "-s", "san-fw"], cwd=ROOT, capture_output=True, text=True, timeout=900, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    return SAN_FW


@pytest.fixture
def harness(san_fw, monkeypatch):
    h = importlib.import_module("test_fw_harness")
    monkeypatch.setattr(h, "FW", san_fw)
    monkeypatch.setenv("ASAN_OPTIONS", "abort_on_error=0:detect_leaks=0")
    return h


@pytest.mark.parametrize("module,case", CASES, ids=[c for _, c in CASES])
def test_firmware_contract_under_sanitizers(harness, tmp_path, module, case):
    fn = getattr(importlib.import_module(module), case)
    wanted = set(inspect.signature(fn).parameters)
    assert not wanted - {"conn", "fw", "tmp_path"}, wanted
    if "conn" not in wanted and "fw" not in wanted:
        fn(tmp_path)
        return
    f = harness.FirmwareProcess(tmp_path / "fw.storage")
    try:
        conn = harness.connect(f)
        try:
            kwargs = {"conn": conn, "fw": f, "tmp_path": tmp_path}
            fn(**{k: kwargs[k] for k in wanted})
        finally:
            conn.close()
    finally:
        rc = f.stop()
        err = f.proc.stderr.read() if f.proc.stderr else ""
        assert rc == 0 and "runtime error" not in err and "AddressSanitizer" not in err, err[-3000:]
