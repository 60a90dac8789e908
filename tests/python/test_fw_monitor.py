"""The telemetry monitor (python -m auvmpc monitor) against the POSIX firmware."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

from auvmpc import monitor
from fw_harness import FirmwareProcess, command, connect, mavlink, send_odometry


def _drive(fw: FirmwareProcess, stop: threading.Event) -> None:
    """Navigation source for the monitor run: a vehicle at (0, 5, 0), armed, on the spiral."""
    conn = connect(fw)
    try:
        send_odometry(conn, 0)
        assert command(conn, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == mavlink.MAV_RESULT_ACCEPTED
        assert command(conn, mavlink.MAV_CMD_MISSION_START).result == mavlink.MAV_RESULT_ACCEPTED
        k = 1
        while not stop.is_set() and k < 20:
            send_odometry(conn, k * 500_000)
            k += 1
            time.sleep(0.05)
    finally:
        conn.close()


def test_monitor_once_shows_the_vehicle_and_records_a_tlog(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    try:
        stop = threading.Event()
        t = threading.Thread(target=_drive, args=(fw, stop))
        t.start()
        t.join(timeout=10)
        stop.set()
        assert not t.is_alive()
        tlog = tmp_path / "monitor.tlog"
        r = subprocess.run([sys.executable, "-m", "auvmpc", "monitor", "--connect", fw.url, "--tlog", str(tlog),
                            "--once", "--timeout", "10"], check=False, capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        out = r.stdout
        assert "SUBMARINE" in out and "ARMED" in out and "mode CIRCLE (spiral)" in out
        assert "tracking error" in out and ("outer  optimal" in out or "outer  iteration_limit" in out)
        assert "tau " in out and "link rx" in out
        assert tlog.exists() and tlog.stat().st_size > 0
        # The tlog replays through the same monitor (a file is a pymavlink connection too).
        view = monitor.VehicleView()
        from pymavlink import mavutil

        log = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
        while (m := log.recv_match()) is not None:
            view.update(m)
        assert view.heartbeat is not None and view.armed
        assert view.mpc is not None and view.tau is not None and view.link is not None
    finally:
        assert fw.stop() == 0


def test_monitor_reports_an_unreachable_vehicle(tmp_path: Path) -> None:
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nobody listens there now
    r = subprocess.run([sys.executable, "-m", "auvmpc", "monitor", "--connect", f"tcp:127.0.0.1:{port}", "--once",
                        "--timeout", "1"], check=False, capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "monitor:" in r.stderr


def test_view_renders_partial_data() -> None:
    view = monitor.VehicleView()
    assert "no heartbeat" in view.render()
    assert not view.complete()




def test_dialect_is_generated_from_the_firmware_xml(tmp_path: Path) -> None:
    target = tmp_path / "auvmpc.py"
    monitor._generate_dialect(target)
    text = target.read_text()
    for name in ("AUVMPC_MPC_STATUS", "AUVMPC_LINK_STATS", "AUVMPC_WATER_CURRENT", "MAVLINK_MSG_ID_ODOMETRY"):
        assert name in text
    mod = monitor.load_dialect()
    # A pack/unpack round trip of the project's status message through the generated codec.
    mav = mod.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mod.MAVLink_auvmpc_mpc_status_message(123, 4, 567, 1.5, 2.5, 0.0, 0.25, 0.125, 7, 8,
                                                mod.AUVMPC_MPC_FLAGS_ARMED, 0, 1, 9, 10)
    back = mav.parse_char(msg.pack(mav))
    assert back.get_type() == "AUVMPC_MPC_STATUS"
    assert (back.time_usec, back.step, back.step_us, back.inner_cost, back.flags, back.inner_status) == (
        123, 4, 567, 2.5, mod.AUVMPC_MPC_FLAGS_ARMED, 1)
