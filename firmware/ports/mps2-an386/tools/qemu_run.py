#!/usr/bin/env python3
"""Run a firmware ELF on QEMU's mps2-an386 as if it were the POSIX firmware.

    qemu_run.py [--elf ELF] [--mavlink-port N] [--can-port N] [--timeout S]

UART0 (MAVLink) and UART1 (SLCAN) become TCP servers on 127.0.0.1 (port 0:
a free port), UART2 (the console) is copied to stdout. The first stdout line
has the POSIX firmware's format, so that a host (hil_sim) can start either
target the same way:

    auvmpc-fw: mavlink tcp:127.0.0.1:P0 can tcp:127.0.0.1:P1 storage qemu-ram

It is printed once QEMU listens on both ports. Exit status: 0 after SIGINT or
SIGTERM (QEMU is killed), 3 when the firmware reported a fault (the
"AUVMPC-FAULT ..." line is on stdout and stderr), 4 on --timeout (seconds of
wall time), 2 for bad arguments or a missing QEMU/ELF, QEMU's status if it
exits by itself.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

DEFAULT_ELF = os.path.join(os.path.dirname(__file__), "..", "..", "..", "..", "build", "mps2-an386", "auvmpc-fw.elf")
EXIT_FAULT, EXIT_TIMEOUT = 3, 4


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def qemu_command(qemu: str, elf: str, ports: tuple[int, int], icount: str) -> list[str]:
    cmd = [qemu, "-M", "mps2-an386", "-icount", icount, "-nographic", "-monitor", "none", "-kernel", elf]
    for p in ports:
        cmd += ["-serial", f"tcp:127.0.0.1:{p},server=on,wait=off,nodelay=on"]
    return cmd + ["-serial", "stdio"]


def wait_listening(proc: subprocess.Popen, ports: tuple[int, int], timeout: float) -> bool:
    """Probe both ports until they accept (QEMU re-listens after the probe closes)."""
    deadline = time.monotonic() + timeout
    pending = list(ports)
    while pending:
        if proc.poll() is not None or time.monotonic() > deadline:
            return False
        try:
            socket.create_connection(("127.0.0.1", pending[0]), timeout=0.5).close()
            pending.pop(0)
        except OSError:
            time.sleep(0.02)
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elf", default=os.path.normpath(DEFAULT_ELF))
    ap.add_argument("--mavlink-port", type=int, default=0)
    ap.add_argument("--can-port", type=int, default=0)
    ap.add_argument("--icount", default="shift=0", help="QEMU -icount option (default shift=0)")
    ap.add_argument("--timeout", type=float, default=None, help="kill QEMU after this many seconds")
    ap.add_argument("--qemu", default=shutil.which("qemu-system-arm") or "qemu-system-arm")
    args = ap.parse_args()

    for name, port in (("--mavlink-port", args.mavlink_port), ("--can-port", args.can_port)):
        if not 0 <= port <= 65535:
            print(f"qemu_run: bad {name} {port} (expected 0..65535)", file=sys.stderr)
            return 2
    if not os.path.exists(args.elf):
        print(f"qemu_run: {args.elf}: no such ELF (make firmware builds it)", file=sys.stderr)
        return 2
    if shutil.which(args.qemu) is None:
        print(f"qemu_run: {args.qemu} not found (make sysdeps installs qemu-system-arm)", file=sys.stderr)
        return 2

    ports = (args.mavlink_port or free_port(), args.can_port or free_port())
    proc = subprocess.Popen(qemu_command(args.qemu, args.elf, ports, args.icount),
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    outcome = {"fault": None}
    stop = threading.Event()

    def on_signal(_sig, _frame):
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    def pump_console():
        assert proc.stdout is not None
        for raw in iter(proc.stdout.readline, b""):
            line = raw.decode(errors="replace").rstrip("\r\n")
            if line:
                print(line, flush=True)
            if line.startswith("AUVMPC-FAULT"):
                outcome["fault"] = line
                print(line, file=sys.stderr, flush=True)
            elif line.startswith("AUVMPC-HALT"):
                break
        stop.set()  # halted, or QEMU's output ended

    try:
        if not wait_listening(proc, ports, timeout=10):
            out = proc.stdout.read().decode(errors="replace") if proc.poll() is not None and proc.stdout else ""
            print(f"qemu_run: QEMU did not come up (ports {ports}): {out.strip()}", file=sys.stderr)
            return 2
        print(f"auvmpc-fw: mavlink tcp:127.0.0.1:{ports[0]} can tcp:127.0.0.1:{ports[1]} storage qemu-ram",
              flush=True)
        reader = threading.Thread(target=pump_console, daemon=True)
        reader.start()
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not stop.wait(0.1):
            if deadline is not None and time.monotonic() > deadline:
                print(f"qemu_run: --timeout {args.timeout} s reached", file=sys.stderr)
                return EXIT_TIMEOUT
        if outcome["fault"] is not None:
            return EXIT_FAULT
        if proc.poll() is not None:
            return proc.returncode
        return 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)


if __name__ == "__main__":
    sys.exit(main())
