"""Helpers of the SITL tests: a `python -m hil_sim sitl` process on free ports,
MAVProxy driven through its stdin/stdout, pymavlink ground stations."""

from __future__ import annotations

import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from auvmpc.monitor import load_dialect

load_dialect()
from pymavlink import mavutil  # noqa: E402

BIN = Path(sys.executable).parent
MAVPROXY = BIN / "mavproxy.py"
REPO = Path(__file__).resolve().parents[2]


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    s = socket.socket(socket.AF_INET, kind)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Lines:
    """The output of a process, line by line, read in the background."""

    def __init__(self, stream: Any):
        self.q: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._pump, args=(stream,), daemon=True).start()

    def _pump(self, stream: Any) -> None:
        for line in iter(stream.readline, ""):
            self.q.put(line)
        self.q.put("")

    def drain(self) -> str:
        """The lines not looked at yet (for a failure's message)."""
        out = []
        while True:
            try:
                out.append(self.q.get_nowait())
            except queue.Empty:
                break
        self.seen.extend(out)
        return "".join(out[-60:])

    def expect(self, pattern: str, timeout: float) -> re.Match:
        """The first new line matching pattern; AssertionError with the tail after timeout."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            try:
                line = self.q.get(timeout=max(0.01, left)) if left > 0 else None
            except queue.Empty:
                line = None
            if line is None:
                raise AssertionError(f"no line matching {pattern!r} within {timeout:g} s; last lines:\n"
                                     + "".join(self.seen[-40:]))
            self.seen.append(line)
            m = re.search(pattern, line)
            if m:
                return m
            if line == "":
                raise AssertionError(f"process output ended before {pattern!r}:\n" + "".join(self.seen[-40:]))


class SitlProcess:
    """`python -m hil_sim sitl` with its own state folder and ports."""

    def __init__(self, state: Path, speed: float = 4.0, udp_port: int | None = None, scenario: str = "paper-none",
                 target: str = "posix", extra: tuple[str, ...] = ()):
        self.port = free_port()
        self.udp_port = udp_port
        cmd = [sys.executable, "-m", "hil_sim", "sitl", "--target", target, "--state", str(state),
               "--mavlink-port", str(self.port), "--speed", str(speed), "--scenario", scenario,
               "--udp-out", f"127.0.0.1:{udp_port}" if udp_port else "none", "--can-port", "0", *extra]
        self.proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     env=dict(os.environ, MAVLINK20="1"))
        self.out = Lines(self.proc.stdout)
        self.out.expect(r"sitl: .* firmware up", 120.0)  # generous: a loaded machine
        # the CAN bus's port (--can-port 0: a free one), as the SITL prints it
        self.can_port = int(self.out.expect(r"sitl: CAN bus .* on tcp:127\.0\.0\.1:(\d+)", 20.0).group(1))
        self.url = f"tcp:127.0.0.1:{self.port}"

    def stop(self) -> int:
        """SIGINT (Ctrl-C) and the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


class MavProxy:
    """MAVProxy 1.8.75 as a user runs it, commands on stdin, its console on stdout."""

    def __init__(self, master: str, workdir: Path, modules: str = "log,wp,param,cmdlong,misc,mode,arm"):
        env = dict(os.environ, HOME=str(workdir), MAVLINK20="1")
        self.proc = subprocess.Popen(
            [sys.executable, str(MAVPROXY), f"--master={master}", "--state-basedir", str(workdir),
             f"--logfile={workdir / 'mav.tlog'}", f"--default-modules={modules}", "--retries", "5", "--nowait"],
            cwd=workdir, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True)
        self.out = Lines(self.proc.stdout)

    def cmd(self, line: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                assert self.proc.stdin is not None
                self.proc.stdin.close()
                self.proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.terminate()
                try:
                    self.proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    self.proc.kill()


def gcs(url: str, **kw: Any) -> Any:
    conn = mavutil.mavlink_connection(url, dialect="auvmpc", source_system=kw.pop("sysid", 250),
                                      source_component=190, **kw)
    return conn


def wait_msg(conn: Any, kind: str | list[str], cond=lambda m: True, timeout: float = 20.0) -> Any:
    kinds = [kind] if isinstance(kind, str) else kind
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = conn.recv_match(type=kinds, blocking=True, timeout=0.2)
        if m is not None and cond(m):
            return m
    raise AssertionError(f"no {kinds} satisfying the condition within {timeout:g} s")
