"""MAVProxy (from PyPI) as a real ground station against the POSIX firmware:
it connects, downloads the parameters (after its MAVFTP attempt is NAKed),
sets one, and records a tlog that mavlogdump.py decodes."""

from __future__ import annotations

import os
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from fw_harness import FirmwareProcess, connect, read_param

BIN = Path(sys.executable).parent
MAVPROXY = BIN / "mavproxy.py"
MAVLOGDUMP = BIN / "mavlogdump.py"


def _reader(stream: Any, out: queue.Queue[str]) -> None:
    for line in iter(stream.readline, ""):
        out.put(line)
    out.put("")


def _wait_line(lines: queue.Queue[str], pattern: str, timeout: float, seen: list[str]) -> re.Match | None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            line = lines.get(timeout=max(0.01, end - time.monotonic()))
        except queue.Empty:
            break
        seen.append(line)
        m = re.search(pattern, line)
        if m:
            return m
        if line == "":
            break
    return None


def _tlog_has_echo(tlog: Path, name: str, value: float) -> bool:
    """Whether the tlog holds the firmware's PARAM_VALUE of name with value (the echo of a set; the
    ground station's own PARAM_SET, logged too, does not count)."""
    from pymavlink import mavutil

    if not tlog.exists():
        return False
    try:
        log = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
        while (m := log.recv_match(type="PARAM_VALUE")) is not None:
            if m.param_id == name and abs(m.param_value - value) < 1e-6 and m.get_srcSystem() == 1:
                return True
    except Exception:  # noqa: BLE001 - a record still being written: not there yet
        return False
    return False


@pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is installed by requirements-dev.txt")
def test_mavproxy_connects_downloads_sets_and_logs(tmp_path: Path) -> None:
    fw = FirmwareProcess(tmp_path / "fw.storage")
    tlog = tmp_path / "gcs.tlog"
    env = dict(os.environ, HOME=str(tmp_path), MAVLINK20="1")
    gcs = subprocess.Popen(
        [sys.executable, str(MAVPROXY), f"--master={fw.url}", f"--logfile={tlog}", "--state-basedir", str(tmp_path),
         "--default-modules=log,signing,wp,ftp,param,cmdlong,misc", "--retries", "5"],
        cwd=tmp_path, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )
    lines: queue.Queue[str] = queue.Queue()
    seen: list[str] = []
    threading.Thread(target=_reader, args=(gcs.stdout, lines), daemon=True).start()
    try:
        got = _wait_line(lines, r"Received (\d+) parameters", 120.0, seen)
        assert got is not None, "MAVProxy did not download the parameters:\n" + "".join(seen[-30:])
        count = int(got.group(1))
        assert count > 100
        assert gcs.stdin is not None
        gcs.stdin.write("param set MIS_SPEED 0.8\n")
        gcs.stdin.flush()
        # MAVProxy sends PARAM_SET and logs the firmware's PARAM_VALUE echo into the tlog: wait for
        # that echo itself (the set's own bytes are in the tlog before it), generously.
        deadline = time.monotonic() + 60.0
        while not _tlog_has_echo(tlog, "MIS_SPEED", 0.8):
            assert time.monotonic() < deadline, "no PARAM_VALUE echo of the set in the tlog:\n" + "".join(seen[-30:])
            assert gcs.poll() is None, "MAVProxy quit before the echo:\n" + "".join(seen[-30:])
            _wait_line(lines, r"MIS_SPEED", 0.2, seen)  # MAVProxy's console meanwhile (and a pause)
        gcs.stdin.close()  # end of input: MAVProxy quits
        gcs.wait(timeout=15)
    finally:
        if gcs.poll() is None:
            gcs.terminate()
            try:
                gcs.wait(timeout=5)
            except subprocess.TimeoutExpired:
                gcs.kill()
    try:
        # The firmware took the value from the ground station (and stored it).
        conn = connect(fw)
        assert abs(read_param(conn, "MIS_SPEED").param_value - 0.8) < 1e-6
        conn.close()
    finally:
        assert fw.stop() == 0
    assert tlog.exists() and tlog.stat().st_size > 0
    dump = subprocess.run([sys.executable, str(MAVLOGDUMP), "--types", "PARAM_VALUE,HEARTBEAT", str(tlog)],
                          check=False, capture_output=True, text=True, timeout=60, env=env)
    assert dump.returncode == 0, dump.stderr
    params = re.findall(r"PARAM_VALUE \{param_id : (\w+), param_value : ([-0-9.e+]+)", dump.stdout)
    names = {n for n, _ in params}
    assert len(names) == count
    assert any(n == "MIS_SPEED" and abs(float(v) - 0.8) < 1e-6 for n, v in params)
    assert re.search(r"HEARTBEAT \{type : 12,", dump.stdout)  # MAV_TYPE_SUBMARINE
