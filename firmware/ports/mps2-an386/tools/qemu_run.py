#!/usr/bin/env python3
"""Run a firmware ELF on QEMU (mps2-an386, or another board's machine) as if it were the POSIX firmware.

    qemu_run.py [--elf ELF] [--machine M] [--mavlink-port N] [--can-port N] [--storage FILE] [--timeout S]

--machine: mps2-an386 (default) or netduinoplus2 (the stm32f405 board,
whose USART1/USART2/USART3 QEMU maps to the three -serial options in that
order, as the mps2-an386 maps UART0/UART1/UART2). The netduinoplus2 image
keeps its parameters in a RAM image under emulation (QEMU's STM32 flash is
ROM): its 4 KiB at 0x2001F000 are what --storage loads and saves there.

UART0 (MAVLink) and UART1 (SLCAN) become TCP servers on 127.0.0.1 (port 0:
a free port), UART2 (the console) is copied to stdout. The first stdout line
has the POSIX firmware's format, so that a host (hil_sim) can start either
target the same way:

    auvmpc-fw: mavlink tcp:127.0.0.1:P0 can tcp:127.0.0.1:P1 storage qemu-ram

It is printed once QEMU listens on both ports. SIGINT/SIGTERM first asks the
firmware for an orderly stop (the line "shutdown" on its console: zero
thrust, STATUSTEXT, disarm; the firmware answers "auvmpc-fw: stopped"),
waiting at most 3 s for it, then ends QEMU. With --storage, FILE (the
board's parameter area: mps2-an386 8 KiB at 0x003FE000, netduinoplus2 4 KiB
at 0x2001F000) is loaded into the board at start
when it exists and written back (atomically, through QMP's pmemsave) when the run ends, so parameters survive a restart as they do with
the POSIX firmware's storage file. Exit status: 0 after SIGINT or
SIGTERM (QEMU is killed), 3 when the firmware reported a fault (the
"AUVMPC-FAULT ..." line is on stdout and stderr), 4 on --timeout (seconds of
wall time), 2 for bad arguments or a missing QEMU/ELF, QEMU's status if it
exits by itself.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

DEFAULT_ELF = os.path.join(os.path.dirname(__file__), "..", "..", "..", "..", "build", "mps2-an386", "auvmpc-fw.elf")
EXIT_FAULT, EXIT_TIMEOUT = 3, 4
# Machines and their storage area (address, size) that the runner preloads and saves:
# mps2-an386: the reserved area of mps2_an386.ld (board.h); netduinoplus2: the
# STM32F405 image's emulation parameter image (.auvmpc_emu_store, hal_stm32.c).
MACHINES = {"mps2-an386": (0x003FE000, 8192), "netduinoplus2": (0x2001F000, 4096)}
# Machines whose serial ports drop what arrives before the firmware enables
# them (QEMU 7.2's STM32 USART drops bytes while UE/RE are off): the ports
# line waits for the board's boot line on the console ("... firmware up").
WAIT_FOR_BOOT = {"netduinoplus2"}
BOOT_MARK = " firmware up"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def qemu_command(qemu: str, elf: str, ports: tuple[int, int], icount: str,
                 monitor: str | None = None, preload: str | None = None,
                 machine: str = "mps2-an386") -> list[str]:
    addr = MACHINES[machine][0]
    cmd = [qemu, "-M", machine, "-icount", icount, "-nographic", "-monitor", "none", "-kernel", elf]
    if monitor:
        cmd += ["-qmp", f"unix:{monitor},server=on,wait=off"]
    if preload:
        cmd += ["-device", f"loader,file={preload},addr={addr:#x},force-raw=on"]
    for p in ports:
        cmd += ["-serial", f"tcp:127.0.0.1:{p},server=on,wait=off,nodelay=on"]
    return cmd + ["-serial", "stdio"]


def qmp_command(path: str, command: str, arguments: dict, timeout: float = 5.0) -> dict:
    """One QMP command over QEMU's unix socket (after the capabilities
    handshake); returns the reply, raises OSError on an error reply."""
    with socket.socket(socket.AF_UNIX) as s:
        s.settimeout(timeout)
        s.connect(path)
        reader = s.makefile("rb")

        def reply() -> dict:
            while True:
                line = reader.readline()
                if not line:
                    raise OSError("QMP connection closed")
                msg = json.loads(line)
                if "return" in msg or "error" in msg:
                    return msg

        json.loads(reader.readline())  # greeting
        s.sendall(json.dumps({"execute": "qmp_capabilities"}).encode() + b"\n")
        reply()
        s.sendall(json.dumps({"execute": command, "arguments": arguments}).encode() + b"\n")
        msg = reply()
        if "error" in msg:
            raise OSError(f"QMP {command}: {msg['error'].get('desc', msg['error'])}")
        return msg


def save_storage(monitor: str, storage: str, workdir: str, machine: str = "mps2-an386") -> bool:
    tmp = os.path.join(workdir, "storage.tmp")
    addr, size = MACHINES[machine]
    try:
        qmp_command(monitor, "pmemsave", {"val": addr, "size": size, "filename": tmp})
    except OSError as e:
        print(f"qemu_run: could not save the storage: {e}", file=sys.stderr)
        return False
    if not os.path.exists(tmp) or os.path.getsize(tmp) != size:
        print("qemu_run: QEMU did not write the storage image", file=sys.stderr)
        return False
    # Next to the target first, then rename: the old image or the new one, never half.
    staged = os.path.abspath(storage) + ".tmp"
    shutil.copyfile(tmp, staged)
    os.replace(staged, storage)
    return True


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
    ap.add_argument("--machine", default="mps2-an386", help="QEMU machine: " + ", ".join(MACHINES))
    ap.add_argument("--mavlink-port", type=int, default=0)
    ap.add_argument("--can-port", type=int, default=0)
    ap.add_argument("--icount", default="shift=0", help="QEMU -icount option (default shift=0)")
    ap.add_argument("--storage", default=None, help="parameter storage image, loaded at start, saved at the end")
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

    if args.machine not in MACHINES:
        print(f"qemu_run: bad --machine {args.machine!r} (expected one of {', '.join(MACHINES)})", file=sys.stderr)
        return 2
    storage_size = MACHINES[args.machine][1]
    preload = None
    if args.storage and os.path.exists(args.storage):
        if os.path.getsize(args.storage) != storage_size:
            print(f"qemu_run: {args.storage}: not a {args.machine} storage image ({storage_size} bytes expected, "
                  f"{os.path.getsize(args.storage)} found)",
                  file=sys.stderr)
            return 2
        preload = os.path.abspath(args.storage)
    workdir = tempfile.mkdtemp(prefix="qemu_run.")
    monitor = os.path.join(workdir, "monitor.sock") if args.storage else None

    ports = (args.mavlink_port or free_port(), args.can_port or free_port())
    proc = subprocess.Popen(qemu_command(args.qemu, args.elf, ports, args.icount, monitor, preload, args.machine),
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    outcome = {"fault": None, "signalled": False}
    stop = threading.Event()
    answered = threading.Event()  # the console answered the shutdown request

    def on_signal(_sig, _frame):
        outcome["signalled"] = True
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    booted = threading.Event()    # the console showed the boot line (or a fault)
    released = threading.Event()  # the ports line is out: console lines may follow

    def pump_console():
        assert proc.stdout is not None
        for raw in iter(proc.stdout.readline, b""):
            line = raw.decode(errors="replace").rstrip("\r\n")
            if BOOT_MARK in line or line.startswith("AUVMPC-FAULT"):
                booted.set()
            released.wait()
            if line:
                print(line, flush=True)
            if line.startswith("AUVMPC-FAULT"):
                outcome["fault"] = line
                print(line, file=sys.stderr, flush=True)
            elif line.startswith("AUVMPC-HALT"):
                break
            elif line == "auvmpc-fw: stopped" or line.startswith("error"):
                answered.set()  # stopped, or a firmware without the request (smoke app)
        answered.set()
        stop.set()  # halted, or QEMU's output ended

    try:
        if not wait_listening(proc, ports, timeout=10):
            out = proc.stdout.read().decode(errors="replace") if proc.poll() is not None and proc.stdout else ""
            print(f"qemu_run: QEMU did not come up (ports {ports}): {out.strip()}", file=sys.stderr)
            return 2
        reader = threading.Thread(target=pump_console, daemon=True)
        reader.start()
        if args.machine in WAIT_FOR_BOOT and not booted.wait(10.0):
            print(f"qemu_run: the firmware did not print its boot line ('{BOOT_MARK.strip()}') within 10 s",
                  file=sys.stderr)
            released.set()
            return 2
        print(f"auvmpc-fw: mavlink tcp:127.0.0.1:{ports[0]} can tcp:127.0.0.1:{ports[1]} storage qemu-ram",
              flush=True)
        released.set()
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not stop.wait(0.1):
            if deadline is not None and time.monotonic() > deadline:
                print(f"qemu_run: --timeout {args.timeout} s reached", file=sys.stderr)
                return EXIT_TIMEOUT
        if outcome["signalled"] and outcome["fault"] is None and proc.poll() is None:
            try:
                proc.stdin.write(b"shutdown\n")
                proc.stdin.flush()
                answered.wait(3.0)
            except OSError:
                pass
        if outcome["fault"] is not None:
            return EXIT_FAULT
        if proc.poll() is not None:
            return proc.returncode
        return 0
    finally:
        if proc.poll() is None and monitor is not None:
            save_storage(monitor, args.storage, workdir, args.machine)
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
        shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
