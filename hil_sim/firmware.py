"""Finding, building and starting a firmware target on free 127.0.0.1 ports.

Both targets expose the same topology (docs/design.md): MAVLink 2 on one TCP byte
stream, SLCAN on another.

* ``posix``: ``auvmpc-fw --mavlink-port 0 --can-port 0 --storage FILE``; the
  ports it bound are on its first line of output.
* ``qemu``: ``qemu-system-arm -M mps2-an386`` with UART0 and UART1 as TCP
  servers on two free ports.
* ``stm32f405``: the STM32F405 board's image under ``qemu-system-arm -M
  netduinoplus2``, USART1 and USART2 as TCP servers (QEMU_TARGETS below).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from .errors import HilError

REPO = Path(__file__).resolve().parents[1]
POSIX_FW = REPO / "build" / "posix" / "auvmpc-fw"
HIL_FW_PATH = REPO / "build" / "hil" / "fw-path"  # written by `make hil-fw` (mk/hil.mk)
QEMU_ELF = REPO / "build" / "mps2-an386" / "auvmpc-fw.elf"
# The QEMU targets: name -> (QEMU machine, make target that builds the ELF, default ELF).
QEMU_TARGETS = {
    "qemu": ("mps2-an386", "firmware", QEMU_ELF),
    "stm32f405": ("netduinoplus2", "stm32f405-fw", REPO / "build" / "stm32f405" / "auvmpc-fw-qemu.elf"),
}


def find_posix_firmware(build: bool = True, precision: str = "float") -> Path:
    """The POSIX firmware with the CAN link that `make hil-fw` names, built on demand.

    precision: "float" (the firmware as shipped, build/posix/auvmpc-fw) or
    "double" (build/hil/auvmpc-fw-double, the same sources in double).
    """
    if precision not in ("float", "double"):
        raise HilError(f"precision: expected float or double, got {precision!r}", "bad_input")
    if build:
        r = subprocess.run(["make", "-s", "hil-fw"], cwd=REPO, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            raise HilError(f"`make hil-fw` failed:\n{r.stdout}{r.stderr}", "setup")
    # fw-path: line 1 the float firmware, line 2 the double one (mk/hil.mk)
    lines = HIL_FW_PATH.read_text().split() if HIL_FW_PATH.is_file() else []
    want = 0 if precision == "float" else 1
    if len(lines) > want and Path(lines[want]).is_file():
        return Path(lines[want])
    if precision == "float" and POSIX_FW.is_file():
        return POSIX_FW
    raise HilError(f"no {precision} POSIX firmware: run `make hil-fw` (or pass --firmware PATH)", "setup")


def _free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class Target:
    """A running firmware: its process and the two TCP ports."""

    def __init__(self, proc: subprocess.Popen, mavlink_port: int, can_port: int, name: str,
                 workdir: tempfile.TemporaryDirectory | None = None):
        self.proc = proc
        self.mavlink_port = mavlink_port
        self.can_port = can_port
        self.name = name
        self._workdir = workdir

    def exit_status(self) -> int | None:
        return self.proc.poll()

    def describe_exit(self) -> str:
        rc = self.proc.poll()
        if rc is None:
            return "still running"
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exited with status {rc}"

    def stop(self, timeout: float = 5.0) -> int | None:
        """SIGTERM, then SIGKILL after timeout; returns the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdout, self.proc.stderr):
            if f is not None:
                f.close()
        if self._workdir is not None:
            self._workdir.cleanup()
            self._workdir = None
        return self.proc.returncode


def _ports_line(proc: subprocess.Popen, what: str, workdir) -> tuple[int, int]:
    """The two ports of a target's first stdout line ("auvmpc-fw: mavlink tcp:... can tcp:...").

    A target that prints anything else is killed, its work directory removed,
    and the line and its stderr named in the error.
    """
    assert proc.stdout is not None
    line = proc.stdout.readline()
    m = re.search(r"mavlink tcp:127\.0\.0\.1:(\d+) can tcp:127\.0\.0\.1:(\d+)", line)
    if not m:
        proc.kill()
        err = proc.stderr.read() if proc.stderr else ""
        proc.wait()
        if workdir is not None:
            workdir.cleanup()
        raise HilError(f"{what} did not start: {line.strip()!r} {err.strip()}", "setup")
    return int(m.group(1)), int(m.group(2))


def start_posix(firmware: Path | None = None, storage: Path | None = None, precision: str = "float") -> Target:
    """Start the POSIX firmware (firmware, or the one of that precision) on free ports with a fresh storage file."""
    fw = Path(firmware) if firmware else find_posix_firmware(precision=precision)
    if not fw.is_file() or not os.access(fw, os.X_OK):
        raise HilError(f"firmware {fw}: not an executable file", "setup")
    workdir = None
    if storage is None:
        workdir = tempfile.TemporaryDirectory(prefix="hil_sim-")
        storage = Path(workdir.name) / "fw.storage"
    proc = subprocess.Popen(
        [str(fw), "--mavlink-port", "0", "--can-port", "0", "--storage", str(storage)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    mav_port, can_port = _ports_line(proc, f"firmware {fw}", workdir)
    return Target(proc, mav_port, can_port, "posix", workdir)


def start_qemu(elf: Path | None = None, qemu: str = "qemu-system-arm", target: str = "qemu") -> Target:
    """Start the Cortex-M4F firmware under QEMU (mps2-an386), UART0/UART1 on free TCP ports.

    target: a key of QEMU_TARGETS; "stm32f405" runs the STM32F405 image on
    QEMU's netduinoplus2 the same way (USART1 MAVLink, USART2 SLCAN, USART3
    the console).

    Runs the board through ``firmware/ports/mps2-an386/tools/qemu_run.py``,
    which takes the POSIX firmware's command line and prints its first line
    (so both targets start the same way): ``-icount shift=0``, UART0
    (MAVLink) and UART1 (SLCAN) as TCP servers on 127.0.0.1 with TCP_NODELAY,
    the console (UART2) on its stdout. SIGTERM (Target.stop) asks the
    firmware for an orderly stop. A fault report of the firmware
    (``AUVMPC-FAULT ...``: hard fault, watchdog on a stuck solver) ends the
    runner with status 3; the report line is kept and named when the run
    stops (docs/pil.md). Without ``elf`` the default ELF is (re)built by
    ``make firmware`` first.
    """
    import threading

    if target not in QEMU_TARGETS:
        raise HilError(f"QEMU target: expected one of {', '.join(QEMU_TARGETS)}, got {target!r}", "bad_input")
    machine, make_target, default_elf = QEMU_TARGETS[target]
    if elf is None:
        r = subprocess.run(["make", "-s", make_target], check=False, cwd=REPO, capture_output=True, text=True)
        if r.returncode != 0 or not default_elf.is_file():
            raise HilError(f"no firmware ELF {default_elf}: `make {make_target}` failed:\n{r.stdout}{r.stderr}",
                           "setup")
        elf = default_elf
    elf = Path(elf)
    if not elf.is_file():
        raise HilError(f"firmware ELF {elf}: no such file (make {make_target} builds {default_elf.relative_to(REPO)})",
                       "setup")
    qemu_path = shutil.which(qemu)
    if qemu_path is None:
        raise HilError(f"{qemu}: not found (make sysdeps installs qemu-system-arm)", "setup")
    runner = REPO / "firmware" / "ports" / "mps2-an386" / "tools" / "qemu_run.py"
    workdir = tempfile.TemporaryDirectory(prefix="hil_sim-qemu-")
    storage = Path(workdir.name) / "board.storage"
    proc = subprocess.Popen(
        [sys.executable, str(runner), "--elf", str(elf), "--qemu", qemu_path, "--machine", machine,
         "--mavlink-port", "0", "--can-port", "0", "--storage", str(storage)],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    mav_port, can_port = _ports_line(proc, "qemu target", workdir)

    class QemuTarget(Target):
        """The QEMU target: its console is read in the background; a fault
        report is named in describe_exit()."""

        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            self.console: list[str] = []
            self.fault: str | None = None
            self._reader = threading.Thread(target=self._pump, daemon=True)
            self._reader.start()

        def _pump(self) -> None:
            try:
                for text in self.proc.stdout:  # type: ignore[union-attr]
                    text = text.rstrip("\r\n")
                    if len(self.console) < 1000:
                        self.console.append(text)
                    if text.startswith("AUVMPC-FAULT") and self.fault is None:
                        self.fault = text
            except (OSError, ValueError):
                pass

        def fault_report(self, timeout: float = 2.0) -> str | None:
            """The firmware's AUVMPC-FAULT line, waiting up to timeout for
            the runner to end when it is ending (it exits 3 on a report)."""
            if self.fault is None:
                try:
                    self.proc.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    return None
                self._reader.join(timeout=1.0)
            return self.fault

        def describe_exit(self) -> str:
            rc = self.proc.poll()
            if self.fault is None and rc is not None:
                self._reader.join(timeout=1.0)
            if self.fault is not None:
                return f"reported a fault ({self.fault})"
            return super().describe_exit()

        def stop(self, timeout: float = 5.0) -> int | None:
            rc = super().stop(timeout)
            self._reader.join(timeout=1.0)
            return rc

    return QemuTarget(proc, mav_port, can_port, target, workdir)
