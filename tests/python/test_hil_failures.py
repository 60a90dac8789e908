"""A HIL run that cannot go on: the firmware killed or wedged mid-run, a TCP
connection dropped. hil_sim stops with a clear error naming the step, exits 1,
and writes the partial JSON (metrics of what was simulated, link statistics).

The faults are injected at a chosen simulation time by wrapping the runner's
ODOMETRY sender; a dropped connection is a real TCP proxy between hil_sim and
the firmware that closes both of its sockets.
"""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import sys
import threading
from pathlib import Path

import pytest

from hil_sim import cli, firmware, runner
from hil_sim.firmware import find_posix_firmware

FAULT_US = 22_000_000  # t = 22 s: past metric_start (20 s), so the partial log has metrics


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


def _at(monkeypatch, action) -> None:
    """Run action(link) once, right after the ODOMETRY of t = FAULT_US is sent."""
    orig = runner._Link.odometry
    done = []

    def odometry(self, t_us, eta, nu):
        orig(self, t_us, eta, nu)
        if t_us == FAULT_US and not done:
            done.append(True)
            action(self)

    monkeypatch.setattr(runner._Link, "odometry", odometry)


def _run_cli(fw: str, tmp_path: Path, *extra: str) -> tuple[int, dict]:
    out = tmp_path / "run.json"
    rc = cli.main(["--target", "posix", "--firmware", fw, "--scenario", "paper-current", "--duration", "30",
                   "--json", str(out), *extra])
    return rc, json.loads(out.read_text())


def _check_partial(doc: dict, kind: str, slack: int = 1) -> None:
    assert doc["error_kind"] == kind, doc["error"]
    # the step whose ODOMETRY went unanswered (the firmware may answer that one before the fault lands)
    step = FAULT_US // 50_000
    assert step <= doc["steps_done"] <= step + slack
    assert f"step {doc['steps_done']}" in doc["error"]
    assert doc["metrics"] is not None  # errors over 20..22 s of what was simulated
    assert doc["metrics"]["position_error"]["mean"] < 0.01
    # set-up + the steps done (+ the failed step's, when the fault came after its RawCommand)
    assert doc["steps_done"] + 1 <= doc["link"]["can"]["raw_commands"] <= doc["steps_done"] + 2


def test_killed_firmware_stops_the_run_with_a_partial_log(fw, tmp_path, monkeypatch, capsys) -> None:
    def kill(link):
        link.target.proc.send_signal(signal.SIGKILL)
        link.target.proc.wait()

    _at(monkeypatch, kill)
    rc, doc = _run_cli(fw, tmp_path)
    assert rc == 1
    _check_partial(doc, "firmware_exited")
    assert "killed by SIGKILL" in doc["error"]
    err = capsys.readouterr().err
    assert f"run stopped after {doc['steps_done']} steps: firmware killed by SIGKILL" in err
    assert "Traceback" not in err


def test_wedged_firmware_times_out_naming_the_step(fw, tmp_path, monkeypatch, capsys) -> None:
    def wedge(link):
        pid = link.target.proc.pid
        os.kill(pid, signal.SIGSTOP)
        # let it go again after hil_sim gave up, so that its SIGTERM is taken
        threading.Timer(1.5, lambda: os.kill(pid, signal.SIGCONT)).start()

    _at(monkeypatch, wedge)
    rc, doc = _run_cli(fw, tmp_path, "--step-timeout", "0.3")
    assert rc == 1
    _check_partial(doc, "timeout")
    assert f"no RawCommand from the firmware for step {doc['steps_done']} within 0.3 s" in doc["error"]
    assert "Traceback" not in capsys.readouterr().err


class CuttableProxy:
    """TCP proxy 127.0.0.1:port -> upstream; cut() closes both sides."""

    def __init__(self, upstream: int):
        self.srv = socket.socket()
        self.srv.bind(("127.0.0.1", 0))
        self.srv.listen(1)
        self.port = self.srv.getsockname()[1]
        self.upstream = upstream
        self.cut_event = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        a, _ = self.srv.accept()
        b = socket.create_connection(("127.0.0.1", self.upstream))
        try:
            while not self.cut_event.is_set():
                r, _, _ = select.select([a, b], [], [], 0.02)
                for s in r:
                    data = s.recv(65536)
                    if not data:
                        return
                    (b if s is a else a).sendall(data)
        finally:
            for s in (a, b):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                s.close()
            self.srv.close()

    def cut(self) -> None:
        self.cut_event.set()
        self.thread.join(timeout=5)


@pytest.mark.parametrize("which", ["mavlink", "can"])
def test_dropped_connection_stops_the_run_with_a_partial_log(fw, tmp_path, monkeypatch, capsys, which) -> None:
    proxies: list[CuttableProxy] = []
    orig_start = firmware.start_posix

    def start_posix(*args, **kwargs):
        target = orig_start(*args, **kwargs)
        proxy = CuttableProxy(getattr(target, f"{which}_port"))
        proxies.append(proxy)
        setattr(target, f"{which}_port", proxy.port)
        return target

    monkeypatch.setattr(firmware, "start_posix", start_posix)
    _at(monkeypatch, lambda link: proxies[0].cut())
    old_switch = sys.getswitchinterval()
    sys.setswitchinterval(1e-4)  # the proxy thread forwards at once, not after the GIL's 5 ms
    try:
        rc, doc = _run_cli(fw, tmp_path)
    finally:
        sys.setswitchinterval(old_switch)
    assert rc == 1
    _check_partial(doc, "connection", slack=1)
    name = "MAVLink" if which == "mavlink" else "CAN"
    assert f"{name} connection to the firmware dropped" in doc["error"]
    assert "Traceback" not in capsys.readouterr().err
