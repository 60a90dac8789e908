"""hil_sim with other ground stations on the firmware, and no orphans.

* Ten stations joining during a lockstep HIL run: the run ends normally and the thruster
  commands are identical to a run without them (the firmware never drops hil_sim's link, the
  navigation source).
* A pymavlink station repeating PARAM_REQUEST_LIST throughout hil_sim's set-up and run: the
  set-up completes (its own list, its own PARAM_SET echoes) and the commands are identical.
* ``python -m hil_sim`` killed with SIGKILL leaves no firmware process and no temporary folder.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from auvmpc import scenarios
from pymavlink import mavutil

import hil_sim.firmware as hfw
from hil_sim import HilConfig, run
from hil_sim.firmware import REPO, find_posix_firmware

DURATION = 6.0  # s: 120 lockstep steps


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


@pytest.fixture(scope="module")
def scn():
    return scenarios.load("paper-current")


@pytest.fixture(scope="module")
def baseline(fw, scn):
    r = run(scn, HilConfig(firmware=fw, duration=DURATION))
    assert r.error is None, r.error
    return r


def capture_targets(monkeypatch) -> list:
    """The targets hil_sim starts (to find the firmware's MAVLink port)."""
    targets: list = []
    real = hfw.start_posix

    def start(*a, **kw):
        t = real(*a, **kw)
        targets.append(t)
        return t

    monkeypatch.setattr(hfw, "start_posix", start)
    return targets


def test_ten_stations_joining_during_a_lockstep_run_change_nothing(fw, scn, baseline, monkeypatch) -> None:
    targets = capture_targets(monkeypatch)
    stations: list[socket.socket] = []
    packer = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    hb = packer.heartbeat_encode(6, 8, 0, 0, 0).pack(packer)  # a GCS's HEARTBEAT

    def progress(done: int, total: int) -> None:
        if not stations and done * 4 >= total:  # ten stations join at once, a quarter into the run
            for _ in range(10):
                s = socket.create_connection(("127.0.0.1", targets[0].mavlink_port), timeout=10)
                s.setblocking(False)
                stations.append(s)
        for s in stations:  # they talk and read, as stations do
            try:
                s.send(hb)
                while s.recv(65536):
                    pass
            except OSError:
                pass

    try:
        r = run(scn, HilConfig(firmware=fw, duration=DURATION), progress=progress)
    finally:
        for s in stations:
            s.close()
    assert len(stations) == 10
    assert r.error is None, r.error
    assert r.steps_done == baseline.steps_done
    assert np.array_equal(r.log["cmd_samples"], baseline.log["cmd_samples"])


# A station of its own (a process, as a ground station is): PARAM_REQUEST_LIST every
# millisecond, reading what comes, until its stdin closes or the firmware goes away (hil_sim
# stops it at the end of the run; closing a socket with the flood unread resets it); then
# prints how many it sent.
FLOOD = r"""
import select, sys
from pymavlink import mavutil
conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sys.argv[1]}", source_system=250, source_component=1,
                                  autoreconnect=False)
conn.mav.param_request_list_send(1, 1)
print("flooding", flush=True)
sent = 1
try:
    while not select.select([sys.stdin], [], [], 0.001)[0]:
        conn.mav.param_request_list_send(1, 1)
        sent += 1
        for _ in range(50):
            if conn.recv_match(blocking=False) is None:
                break
except OSError:
    pass  # the firmware ended
print(sent, flush=True)
"""


def test_a_param_request_list_flood_during_set_up_does_not_fail_hil_sim(fw, scn, baseline, monkeypatch) -> None:
    floods: list[subprocess.Popen] = []
    real = hfw.start_posix

    def start(*a, **kw):
        t = real(*a, **kw)
        p = subprocess.Popen([sys.executable, "-c", FLOOD, str(t.mavlink_port)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
        floods.append(p)
        assert p.stdout is not None and p.stdout.readline().strip() == "flooding"  # before hil_sim asks anything
        return t

    monkeypatch.setattr(hfw, "start_posix", start)
    try:
        r = run(scn, HilConfig(firmware=fw, duration=DURATION))
    finally:
        outs = [p.communicate(input="", timeout=30)[0] for p in floods]
    assert len(floods) == 1
    assert r.error is None, r.error
    assert int(outs[0].split()[-1]) > 20  # it really flooded (about 70-300 requests, with the load)
    assert np.array_equal(r.log["cmd_samples"], baseline.log["cmd_samples"])


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def comm(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


def gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_sigkilled_hil_sim_leaves_no_firmware_and_no_folder(fw, tmp_path: Path) -> None:
    env = dict(os.environ, TMPDIR=str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-m", "hil_sim", "--firmware", fw, "--scenario", "paper-current",
                             "--duration", "600"], cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        end = time.monotonic() + 60
        fw_pid = None
        while fw_pid is None:
            assert time.monotonic() < end and proc.poll() is None, "hil_sim did not start its firmware"
            fw_pid = next((p for p in children(proc.pid) if comm(p).startswith("auvmpc-fw")), None)
            time.sleep(0.05)
        assert list(tmp_path.glob("hil_sim-*")), "no temporary folder"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        end = time.monotonic() + 15
        while not (gone(fw_pid) and not list(tmp_path.glob("hil_sim-*"))):
            assert time.monotonic() < end, (f"after SIGKILL: firmware {fw_pid} gone {gone(fw_pid)}, "
                                            f"folders {list(tmp_path.glob('hil_sim-*'))}")
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
