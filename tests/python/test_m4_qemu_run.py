"""tools/qemu_run.py: the QEMU target started like the POSIX firmware (ports
on the first stdout line, console on stdout, exit status for a fault)."""
from __future__ import annotations

import re
import signal
import socket
import subprocess
import sys
import time

import pytest

from test_m4_smoke import ELF, QEMU, ROOT

RUNNER = ROOT / "firmware" / "ports" / "mps2-an386" / "tools" / "qemu_run.py"
FIRST_LINE = re.compile(r"^auvmpc-fw: mavlink tcp:127\.0\.0\.1:(\d+) can tcp:127\.0\.0\.1:(\d+) storage qemu-ram$")

pytestmark = pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")


@pytest.fixture(scope="module")
def smoke_elf():
    subprocess.run(["make", "-s", "m4-smoke"], cwd=ROOT, check=True, capture_output=True, timeout=300)
    return ELF


@pytest.fixture
def runner(smoke_elf):
    proc = subprocess.Popen([sys.executable, str(RUNNER), "--elf", str(smoke_elf), "--timeout", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)


def ask(sock: socket.socket, line: str) -> str:
    sock.sendall(line.encode() + b"\n")
    buf = b""
    sock.settimeout(10)
    while not buf.endswith(b"\r\n"):
        chunk = sock.recv(4096)
        assert chunk, "connection closed"
        buf += chunk
    return buf.decode().strip()


def test_ports_line_streams_and_clean_stop(runner):
    m = FIRST_LINE.match(runner.stdout.readline().strip())
    assert m, "first line does not announce the ports"
    socks = [socket.create_connection(("127.0.0.1", int(p)), timeout=5) for p in m.groups()]
    try:
        assert ask(socks[0], "ping") == "pong uart0"
        assert ask(socks[1], "ping") == "pong uart1"
    finally:
        for s in socks:
            s.close()
    runner.send_signal(signal.SIGTERM)
    assert runner.wait(timeout=10) == 0
    assert "auvmpc smoke: mps2-an386 up" in runner.stdout.read()


def test_fault_ends_the_run_with_the_report(runner):
    m = FIRST_LINE.match(runner.stdout.readline().strip())
    assert m
    with socket.create_connection(("127.0.0.1", int(m.group(1))), timeout=5) as s:
        s.sendall(b"fault div0\n")
        t0 = time.monotonic()
        assert runner.wait(timeout=20) == 3
    assert time.monotonic() - t0 < 20
    err = runner.stderr.read()
    assert re.search(r"^AUVMPC-FAULT type=UsageFault .*cfsr=0x02000000", err, re.M), err


def test_missing_elf_is_a_clear_error(tmp_path):
    r = subprocess.run([sys.executable, str(RUNNER), "--elf", str(tmp_path / "nope.elf")],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert "no such ELF" in r.stderr


def start(elf, *extra):
    proc = subprocess.Popen([sys.executable, str(RUNNER), "--elf", str(elf), "--timeout", "60", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    m = FIRST_LINE.match(proc.stdout.readline().strip())
    if not m:
        proc.kill()
        raise AssertionError(f"no ports line: {proc.stderr.read()}")
    return proc, int(m.group(1))


def test_storage_image_survives_a_restart(smoke_elf, tmp_path):
    storage = tmp_path / "board.storage"
    proc, port = start(smoke_elf, "--storage", str(storage))
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            assert ask(s, "pload") == "pload none"
            assert ask(s, "psave kept across runs") == "psave ok"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert storage.stat().st_size == 8192
    proc, port = start(smoke_elf, "--storage", str(storage))
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            assert ask(s, "pload") == "pload ok kept across runs"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=15) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    # Not an image of this board: refused with a clear message.
    storage.write_bytes(b"short")
    r = subprocess.run([sys.executable, str(RUNNER), "--elf", str(smoke_elf), "--storage", str(storage)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "not a mps2-an386 storage image (8192 bytes expected, 5 found)" in r.stderr
