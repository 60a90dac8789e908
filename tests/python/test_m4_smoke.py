"""The mps2-an386 port under QEMU: the smoke ELF answers on both UARTs, its
clock counts instructions under -icount shift=0, the FPU is on, parameter
storage survives a torn write, one controller step matches the host float
build, and provoked faults are reported over the console and halt the board.

QEMU runs as

    qemu-system-arm -M mps2-an386 -icount shift=0 -nographic -monitor none
        -kernel auvmpc-smoke.elf
        -serial tcp:127.0.0.1:P0,server=on,wait=off,nodelay=on   (UART0)
        -serial tcp:127.0.0.1:P1,server=on,wait=off,nodelay=on   (UART1)
        -serial file:console.log                                 (UART2)

and is always killed at the end of each test.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
ELF = ROOT / "build" / "mps2-an386" / "auvmpc-smoke.elf"
QEMU = shutil.which("qemu-system-arm")
INSNS_PER_CYCLE = 40  # 25 MHz clock, 1 ns per instruction under -icount shift=0

pytestmark = pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")


@pytest.fixture(scope="module")
def elf() -> Path:
    """The smoke ELF, built (or brought up to date) by the port's make rule."""
    subprocess.run(["make", "-s", "m4-smoke"], cwd=ROOT, check=True, capture_output=True, timeout=300)
    assert ELF.exists()
    return ELF


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Board:
    """One QEMU mps2-an386 running an ELF, with its two UARTs connected."""

    def __init__(self, elf: Path, tmp: Path):
        self.console_path = tmp / "console.log"
        self.ports = (free_port(), free_port())
        cmd = [QEMU, "-M", "mps2-an386", "-icount", "shift=0", "-nographic", "-monitor", "none",
               "-kernel", str(elf)]
        for p in self.ports:
            cmd += ["-serial", f"tcp:127.0.0.1:{p},server=on,wait=off,nodelay=on"]
        cmd += ["-serial", f"file:{self.console_path}"]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.socks = [self._connect(p) for p in self.ports]
        self.pending = [b"", b""]

    def _connect(self, port: int) -> socket.socket:
        deadline = time.monotonic() + 10
        while True:
            if self.proc.poll() is not None:
                out = self.proc.stdout.read().decode(errors="replace") if self.proc.stdout else ""
                raise RuntimeError(f"QEMU exited with {self.proc.returncode}: {out}")
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=1)
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                return s
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def send(self, uart: int, line: str) -> None:
        self.socks[uart].sendall(line.encode() + b"\n")

    def read_until(self, uart: int, marker: bytes, timeout: float = 10.0) -> bytes:
        """Bytes up to and including the first `marker` (TimeoutError if none)."""
        s = self.socks[uart]
        deadline = time.monotonic() + timeout
        while marker not in self.pending[uart]:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {marker!r} on UART{uart}; got {self.pending[uart][-300:]!r}")
            s.settimeout(min(left, 0.5))
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                continue
            if not chunk:
                raise ConnectionError(f"UART{uart} closed; got {self.pending[uart][-300:]!r}")
            self.pending[uart] += chunk
        head, _, rest = self.pending[uart].partition(marker)
        self.pending[uart] = rest
        return head + marker

    def ask(self, uart: int, line: str, timeout: float = 10.0) -> str:
        self.send(uart, line)
        return self.read_until(uart, b"\r\n", timeout).decode().strip()

    def console(self) -> str:
        return self.console_path.read_text(errors="replace") if self.console_path.exists() else ""

    def close(self) -> None:
        for s in self.socks:
            s.close()
        self.proc.kill()
        self.proc.wait(timeout=10)
        if self.proc.stdout:
            self.proc.stdout.close()


@pytest.fixture
def board(elf, tmp_path):
    b = Board(elf, tmp_path)
    try:
        yield b
    finally:
        b.close()


def fields(reply: str) -> dict[str, str]:
    return dict(re.findall(r"(\w+)=(\S+)", reply))


def test_answers_on_both_uarts(board):
    assert board.ask(0, "ping") == "pong uart0"
    assert board.ask(1, "ping") == "pong uart1"
    long_text = "".join(chr(33 + (i * 7) % 90) for i in range(150))
    assert board.ask(0, "echo " + long_text) == long_text
    assert board.ask(1, "echo over slcan's uart") == "over slcan's uart"
    assert board.ask(0, "nonsense") == "error unknown command"
    assert board.console().startswith("auvmpc smoke: mps2-an386 up")


def test_both_uarts_under_load_lose_nothing(board):
    """Bursts on both UARTs at once, far beyond one ring, come back complete
    and in order (RX back-pressure, TX pump)."""
    n = 300
    lines = {u: [f"echo u{u}-{i:04d}-" + "x" * 40 for i in range(n)] for u in (0, 1)}
    for u in (0, 1):
        board.socks[u].sendall("".join(line + "\n" for line in lines[u]).encode())
    for u in (0, 1):
        got = [board.read_until(u, b"\r\n", timeout=60).decode().strip() for _ in range(n)]
        assert got == [line[5:] for line in lines[u]]
    stats = fields(board.ask(0, "stats"))
    for u in (0, 1):
        rx, rx_dropped, tx, tx_dropped = (int(v) for v in stats[f"uart{u}"].split("/"))
        assert rx_dropped == 0 and tx_dropped == 0
        assert rx >= sum(len(line) + 1 for line in lines[u])


def test_clock_counts_instructions_under_icount(board):
    """calib n runs exactly 2n instructions; the 25 MHz SysTick clock must see
    2n/40 cycles, across many 1 ms SysTick wraps."""
    for n in (100_000, 10_000_000):
        f = fields(board.ask(0, f"calib {n}", timeout=60))
        insns, cycles = int(f["insns"]), int(f["cycles"])
        assert insns == 2 * n
        assert cycles * INSNS_PER_CYCLE == pytest.approx(insns, rel=0.002, abs=200)
    info = fields(board.ask(0, "info"))
    assert info["cycle_hz"] == "25000000"
    # QEMU 7.2 does not model the DWT cycle counter (docs/firmware-m4.md).
    assert info["dwt_cyccnt_delta"] == "0"


def test_fpu_is_enabled(board):
    f = fields(board.ask(1, "fpu"))
    assert int(f["cpacr"], 16) & 0x00F00000 == 0x00F00000
    assert float(f["sqrt2x1000"]) == pytest.approx(1000 * math.sqrt(2), abs=0.002)


def test_parameter_storage(board):
    assert board.ask(0, "store raw bytes") == "store ok"
    assert board.ask(0, "load") == "load ok raw bytes"
    assert board.ask(0, "pload") == "pload none"
    assert board.ask(0, "psave first image") == "psave ok"
    assert board.ask(0, "pload") == "pload ok first image"
    assert board.ask(0, "psave second image") == "psave ok"
    assert board.ask(0, "pload") == "pload ok second image"
    # A save writes both copies: a page whose CRC fails (a torn write, a flipped bit) leaves
    # the other copy, and nothing stored is lost.
    assert board.ask(0, "ptorn").startswith("ptorn page=")
    assert board.ask(0, "pload") == "pload ok second image"
    assert board.ask(0, "psave third") == "psave ok"
    assert board.ask(0, "pload") == "pload ok third"


def paper_reference(ts: float, k: int, np_outer: int) -> np.ndarray:
    w = 0.03
    rows = []
    for i in range(np_outer):
        t = np.float32(ts * (k + i + 1))
        dx, dy, dz = 10 * w * math.cos(w * t), -10 * w * math.sin(w * t), -0.05
        rows.append([10 * math.sin(w * t), 10 * math.cos(w * t), dz * t,
                     math.atan2(-dz, math.hypot(dx, dy)), math.atan2(dy, dx)])
    return np.array(rows)


def test_one_controller_step_matches_host_float_build(board):
    info = fields(board.ask(0, "info"))
    assert info["mpc"] == "1", "the smoke ELF was built without the core library"
    native = pytest.importorskip("auvmpc.native")
    ctl = native.Controller("float")
    eta = np.array([0.0, 5.0, 0.0, 0.0, 0.0])
    nu = np.zeros(5)
    for k in range(3):
        reply = board.ask(0, "mpc", timeout=30)
        f = fields(reply)
        assert f["err"] == "AUVMPC_OK", reply
        host = ctl.step(eta, nu, paper_reference(ctl.settings["ts"], k, ctl.np_outer))
        assert f["outer"] == host.outer.status and f["inner"] == host.inner.status
        tau = np.array([float(v) for v in f["tau"].split(",")])
        np.testing.assert_allclose(tau, host.tau, rtol=2e-3, atol=0.01)
        assert int(f["step_insns"]) > 0
        assert int(f["stack_used"]) < 4096
    # The parts timed apart (cold solves) add up to about one step.
    prof = fields(board.ask(0, "mpcprof", timeout=30))
    parts = {k: int(v) for k, v in prof.items() if k.endswith("_insns")}
    assert set(parts) == {"outer_build_insns", "outer_solve_insns", "inner_build_insns", "inner_solve_insns"}
    assert all(v > 0 for v in parts.values())
    assert 0.5 < sum(parts.values()) / int(f["step_insns"]) < 2.0
    assert int(prof["outer_n"]) == 5 * ctl.settings["outer"]["nc"]
    print(f"\nmps2-an386: one controller step = {f['step_insns']} instructions "
          f"({', '.join(f'{k[:-6]} {v}' for k, v in parts.items())}), "
          f"stack painted {f['stack_used']} B, controller {f['ctl_bytes']} B")


FAULTS = {
    # kind: (type, CFSR bits that must be set, HFSR bits that must be set)
    "hard": ("HardFault", 1 << 17, 1 << 30),      # INVSTATE, escalated: FORCED
    "usage": ("UsageFault", 1 << 16, 0),          # UNDEFINSTR
    "div0": ("UsageFault", 1 << 25, 0),           # DIVBYZERO
    "bus": ("BusFault", (1 << 9) | (1 << 15), 0),  # PRECISERR, BFARVALID
    "stack": ("MemManage", (1 << 1) | (1 << 7), 0),  # DACCVIOL, MMARVALID (MPU guard)
    "watchdog": ("Watchdog", 0, 0),
}


def smoke_fault_range(elf: Path) -> tuple[int, int]:
    out = subprocess.run(["arm-none-eabi-nm", "-S", str(elf)], check=True, capture_output=True, text=True).stdout
    m = re.search(r"^([0-9a-f]+) ([0-9a-f]+) t auvmpc_smoke_fault$", out, re.M)
    assert m, "auvmpc_smoke_fault not in the ELF"
    start = int(m.group(1), 16)
    return start, start + int(m.group(2), 16)


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_fault_is_reported_and_halts(board, elf, kind):
    what, cfsr_bits, hfsr_bits = FAULTS[kind]
    assert board.ask(0, "ping") == "pong uart0"
    board.send(0, f"fault {kind}")
    report = board.read_until(0, b"AUVMPC-HALT\r\n", timeout=20).decode()
    line = next(ln for ln in report.splitlines() if ln.startswith("AUVMPC-FAULT"))
    f = fields(line)
    assert f["type"] == what, line
    assert int(f["cfsr"], 16) & cfsr_bits == cfsr_bits, line
    assert int(f["hfsr"], 16) & hfsr_bits == hfsr_bits, line
    if kind in ("usage", "div0", "bus", "watchdog"):
        lo, hi = smoke_fault_range(elf)
        assert lo <= int(f["pc"], 16) < hi, f"stacked pc outside auvmpc_smoke_fault: {line}"
    if kind == "bus":
        assert f["bfar"] == "0x60000000"
    if kind == "stack":
        assert int(f["stack_used"]) > 4000  # the whole 4 KiB stack
        assert f.get("cause") == "stack_overflow", line
    else:
        assert "cause" not in f, line
    # The same report on the console, and the board answers no more.
    deadline = time.monotonic() + 5
    while "AUVMPC-HALT" not in board.console() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert line in board.console()
    board.send(1, "ping")
    with pytest.raises(TimeoutError):
        board.read_until(1, b"\r\n", timeout=1.0)
    assert board.proc.poll() is None  # halted, not crashed: QEMU still runs
