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


# ---- the application's own contract tests, run against the M4 image --------
#
# tools/qemu_run.py takes the POSIX firmware's options and prints its first
# line, so the harness of tests/python/fw_harness.py drives the QEMU
# target unchanged once its FW points at the runner.

RUNNER = ROOT / "firmware" / "ports" / "mps2-an386" / "tools" / "qemu_run.py"

APP_CASES = [
    ("test_fw_harness", "test_heartbeat_says_submarine_disarmed_standby"),
    ("test_fw_harness", "test_sigterm_and_sigint_stop_cleanly"),
    ("test_fw_harness", "test_timesync_is_answered"),
    ("test_fw_harness", "test_mavftp_gets_a_nak"),
    ("test_fw_harness", "test_unknown_command_is_unsupported_and_counted"),
    ("test_fw_harness", "test_autopilot_version_on_request"),
    ("test_fw_control", "test_arm_and_start_refused_without_navigation"),
    ("test_fw_control", "test_disarmed_odometry_gives_zero_thrust"),
    ("test_fw_control", "test_arm_start_odometry_runs_steps_with_finite_tau"),
    ("test_fw_control", "test_failsafe_on_lost_navigation_and_recovery"),
    ("test_fw_control", "test_navigation_clock_going_back_restarts_the_schedule"),
    ("test_fw_params", "test_full_list_is_consistent_with_count_and_index"),
    ("test_fw_params", "test_set_and_read_back"),
    ("test_fw_params", "test_out_of_range_wrong_type_and_inconsistent_sets_are_refused"),
    ("test_fw_mission", "test_upload_and_read_back"),
    ("test_fw_mission", "test_out_of_order_items_are_dropped_and_re_requested"),
    ("test_fw_mission", "test_bad_items_and_counts_are_refused_and_the_old_mission_kept"),
    ("test_fw_mission", "test_mission_is_flown_with_current_and_reached"),
    ("test_fw_badinput", "test_random_bytes_truncated_frames_bad_crc_and_unknown_ids"),
    ("test_fw_badinput", "test_bad_odometry_is_dropped_and_counted"),
    ("test_fw_signing", "test_signing_accepts_signed_and_refuses_the_rest"),
]


@pytest.fixture
def harness(fw_elf, monkeypatch):
    import importlib

    h = importlib.import_module("fw_harness")
    monkeypatch.setattr(h, "FW", RUNNER)
    monkeypatch.setattr(importlib.import_module("test_fw_harness"), "FW", RUNNER)  # its tests' own name
    return h


@pytest.mark.parametrize("module,case", APP_CASES, ids=[c for _, c in APP_CASES])
def test_application_contract_on_the_m4_image(harness, tmp_path, module, case):
    """The POSIX target's test, unchanged, with the firmware under QEMU. Its
    arguments are provided as its own fixtures would: conn, fw, tmp_path."""
    import importlib
    import inspect

    fn = getattr(importlib.import_module(module), case)
    wanted = set(inspect.signature(fn).parameters)
    unknown = wanted - {"conn", "fw", "tmp_path"}
    assert not unknown, f"{case} needs fixtures this runner does not provide: {unknown}"
    if "conn" not in wanted and "fw" not in wanted:
        fn(tmp_path)  # the case starts its own firmware processes (FW points at the runner)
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
        assert f.stop() == 0, "the firmware reported a fault (see the console output)"


def test_parameters_survive_a_restart_of_the_m4_image(harness, tmp_path):
    storage = tmp_path / "m4.storage"
    f = harness.FirmwareProcess(storage)
    c = harness.connect(f)
    c.mav.param_set_send(1, 1, b"SPI_RADIUS", 12.5, harness.mavlink.MAV_PARAM_TYPE_REAL32)
    assert harness.wait_msg(c, "PARAM_VALUE", cond=lambda m: m.param_id == "SPI_RADIUS").param_value == 12.5
    c.close()
    assert f.stop() == 0
    assert storage.stat().st_size == 8192  # the board's storage area, saved by qemu_run
    f2 = harness.FirmwareProcess(storage)
    c2 = harness.connect(f2)
    try:
        assert harness.read_param(c2, "SPI_RADIUS").param_value == 12.5
        assert harness.read_param(c2, "MIS_SPEED").param_value == 0.5
    finally:
        c2.close()
        assert f2.stop() == 0
