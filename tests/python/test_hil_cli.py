"""python -m hil_sim: bad arguments and scenarios exit 2 with a message naming what is wrong, no traceback;
--gcs forwards the MAVLink stream both ways to a pymavlink UDP ground station."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from auvmpc import monitor
from pymavlink import mavutil

from hil_sim import cli
from hil_sim.firmware import REPO, find_posix_firmware

SCENARIO = "paper-current"


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


def _toml(tmp_path: Path, trajectory: str, extra: str = "") -> str:
    p = tmp_path / "scn.toml"
    p.write_text(f'name = "t"\nduration = 30.0\n[trajectory]\n{trajectory}\n{extra}', encoding="utf-8")
    return str(p)


@pytest.mark.parametrize("argv, words", [
    (["--scenario", "no-such-scenario"], "no-such-scenario"),
    (["--scenario", SCENARIO, "--duration", "-1"], "--duration: expected a positive number"),
    (["--scenario", SCENARIO, "--duration", "nan"], "--duration: expected a positive number"),
    (["--scenario", SCENARIO, "--thruster-tau", "-0.1"], "--thruster-tau"),
    (["--scenario", SCENARIO, "--step-timeout", "0"], "--step-timeout"),
    (["--scenario", SCENARIO, "--firmware", "/nonexistent/auvmpc-fw"], "/nonexistent/auvmpc-fw: not an existing"),
    (["--scenario", SCENARIO, "--gcs", "localhost"], "--gcs 'localhost': expected udpout:HOST:PORT"),
    (["--scenario", SCENARIO, "--odometry-every", "0"], "--odometry-every: expected an integer >= 1"),
    (["--scenario", SCENARIO, "--odometry-every", "3"], "odometry_every: expected a divisor of ts / plant.dt = 10"),
    (["--scenario", SCENARIO, "--parity", "--duration", "10"], "--parity: --duration 10 s leaves nothing"),
])
def test_bad_arguments_exit_2_with_a_message(argv, words, capsys, fw) -> None:
    if "--firmware" not in argv:
        argv = [*argv, "--firmware", fw]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert words in err, err
    assert "Traceback" not in err


def test_scenarios_the_firmware_cannot_run_exit_2(tmp_path, capsys, fw) -> None:
    # a station the firmware's mission cannot end in (pitched) and a delayed start
    station = _toml(tmp_path, 'type = "station"\nposition = [0.0, 0.0, 1.0]\ntheta = 0.2')
    assert cli.main(["--scenario", station, "--firmware", fw]) == 2
    err = capsys.readouterr().err
    assert "key 'trajectory.theta' = 0.2: expected 0 for a HIL/PIL run" in err and str(station) in err
    late = _toml(tmp_path, 'type = "waypoints"\npoints = [[0, 0, 1], [5, 0, 1]]\nspeed = 0.5\nstart_time = 3.0')
    assert cli.main(["--scenario", late, "--firmware", fw]) == 2
    err = capsys.readouterr().err
    assert "key 'trajectory.start_time' = 3.0: expected 0" in err and "Traceback" not in err
    bad = _toml(tmp_path, 'type = "spiral"\nradius = "ten"')
    assert cli.main(["--scenario", bad, "--firmware", fw]) == 2
    err = capsys.readouterr().err
    assert "radius" in err and "Traceback" not in err


@pytest.mark.parametrize("argv, words", [
    (["--target", "vxworks", "--scenario", SCENARIO], "invalid choice: 'vxworks'"),
    (["--scenario", "no-such-scenario"], "no-such-scenario"),
])
def test_command_line_errors_have_no_traceback(argv, words) -> None:
    r = subprocess.run([sys.executable, "-m", "hil_sim", *argv], cwd=REPO, capture_output=True, text=True,
                       timeout=60, check=False)
    assert r.returncode == 2
    assert words in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_gcs_forwarding_both_ways_to_a_pymavlink_ground_station(tmp_path, fw) -> None:
    monitor.load_dialect()
    gcs = mavutil.mavlink_connection("udpin:127.0.0.1:0", dialect="auvmpc", source_system=250,
                                     source_component=190)
    port = gcs.port.getsockname()[1]
    out = tmp_path / "run.json"
    proc = subprocess.Popen([sys.executable, "-m", "hil_sim", "--firmware", fw, "--scenario", "paper-none",
                             "--duration", "150", "--gcs", f"udpout:127.0.0.1:{port}", "--json", str(out)],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: dict[str, int] = {}
    param = ack = None
    asked = False
    try:
        end = time.monotonic() + 30
        while time.monotonic() < end and (param is None or ack is None):
            m = gcs.recv_match(blocking=True, timeout=0.5)
            if m is None:
                if proc.poll() is not None:
                    break
                continue
            if m.get_srcSystem() != 1:
                continue
            seen[m.get_type()] = seen.get(m.get_type(), 0) + 1
            if not asked and seen.get("ATTITUDE"):
                # the other way: the ground station asks the firmware through hil_sim
                gcs.mav.param_request_read_send(1, 1, b"MPC_TS", -1)
                asked = True
            if m.get_type() == "PARAM_VALUE" and m.param_id == "MPC_TS" and asked and param is None:
                param = m
                # and a command: MAV_CMD_REQUEST_MESSAGE for the firmware's link statistics
                gcs.mav.command_long_send(1, 1, 512, 0, 42201, 0, 0, 0, 0, 0, 0)
            if m.get_type() == "COMMAND_ACK" and m.command == 512 and param is not None:
                ack = m
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        gcs.close()
    assert proc.returncode == 0, stderr
    assert seen.get("ATTITUDE", 0) >= 1 and seen.get("AUVMPC_MPC_STATUS", 0) >= 1, seen
    assert param is not None, f"no PARAM_VALUE answer through --gcs; saw {seen}"
    assert param.param_value == 0.5
    assert ack is not None and ack.result == 0, seen  # MAV_RESULT_ACCEPTED, through hil_sim both ways
    doc = json.loads(out.read_text())
    assert doc["link"]["mavlink_tx"]["gcs_bytes"] > 0
    assert "| paper-none | HIL posix |" in stdout
