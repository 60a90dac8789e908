"""Finding, building and starting a firmware on free 127.0.0.1 ports: the two
kinds of launch the target registry (hil_sim.targets) names.

Every firmware exposes the same topology (docs/design.md): MAVLink 2 on one
TCP byte stream, SLCAN on another.

* a process (``posix``): ``auvmpc-fw --mavlink-port 0 --can-port 0 --storage
  FILE``; the ports it bound are on its first line of output;
* a board under QEMU (``qemu``: ``-M mps2-an386``): the board's runner
  script, with the same command line and first line, UART0 and UART1 as TCP
  servers on two free ports.
"""

from __future__ import annotations

import ctypes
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


def _pdeathsig() -> None:
    """In the child: SIGTERM when the parent dies (Linux prctl PR_SET_PDEATHSIG)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)
    except OSError:
        pass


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


def start_posix(firmware: Path | None = None, storage: Path | None = None, precision: str = "float",
                mavlink_port: int = 0, udp_out: str | None = None, name: str = "posix",
                die_with_parent: bool = False) -> Target:
    """Start the POSIX firmware (firmware, or the one of that precision) with its storage file
    (None: a fresh one in a temporary folder), MAVLink on mavlink_port (0: a free one; several
    clients) and UDP to udp_out, SLCAN on a free port. die_with_parent: SIGTERM to it when this
    process dies (the SITL, which runs until Ctrl-C)."""
    fw = Path(firmware) if firmware else find_posix_firmware(precision=precision)
    if not fw.is_file() or not os.access(fw, os.X_OK):
        raise HilError(f"firmware {fw}: not an executable file", "setup")
    workdir = None
    if storage is None:
        workdir = tempfile.TemporaryDirectory(prefix="hil_sim-")
        storage = Path(workdir.name) / "fw.storage"
    cmd = [str(fw), "--mavlink-port", str(mavlink_port), "--can-port", "0", "--storage", str(storage)]
    if udp_out:
        cmd += ["--udp-out", udp_out]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_pdeathsig if die_with_parent else None)  # noqa: PLW1509
    mav_port, can_port = _ports_line(proc, f"firmware {fw}", workdir)
    return Target(proc, mav_port, can_port, name, workdir)


def start_qemu(elf: Path, runner: Path, qemu: str = "qemu-system-arm", runner_args: tuple[str, ...] = (),
               storage: Path | None = None, name: str = "qemu", machine: str | None = None,
               die_with_parent: bool = False) -> Target:
    """Start a firmware ELF on a QEMU board, UART0/UART1 on free TCP ports.

    elf, runner: the image and the board's runner script, as the target
    registry (hil_sim.targets) names them (it builds the image first);
    runner_args the runner's extra arguments, storage the board's storage
    image (None: a fresh one in a temporary folder), machine only named in
    messages. Runs the board through e.g.
    ``firmware/ports/mps2-an386/tools/qemu_run.py``,
    which takes the POSIX firmware's command line and prints its first line
    (so both targets start the same way): ``-icount shift=0``, UART0
    (MAVLink) and UART1 (SLCAN) as TCP servers on 127.0.0.1 with TCP_NODELAY,
    the console (UART2) on its stdout. SIGTERM (Target.stop) asks the
    firmware for an orderly stop. A fault report of the firmware
    (``AUVMPC-FAULT ...``: hard fault, watchdog on a stuck solver) ends the
    runner with status 3; the report line is kept and named when the run
    stops (docs/pil.md).
    """
    import threading

    elf = Path(elf)
    if not elf.is_file():
        raise HilError(f"firmware ELF {elf}: no such file (the target's make target builds it)", "setup")
    qemu_path = shutil.which(qemu)
    if qemu_path is None:
        raise HilError(f"{qemu}: not found (make sysdeps installs qemu-system-arm)", "setup")
    workdir = None
    if storage is None:
        workdir = tempfile.TemporaryDirectory(prefix="hil_sim-qemu-")
        storage = Path(workdir.name) / "board.storage"
    proc = subprocess.Popen(
        [sys.executable, str(runner), "--elf", str(elf), "--qemu", qemu_path,
         "--mavlink-port", "0", "--can-port", "0", "--storage", str(storage), *runner_args],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_pdeathsig if die_with_parent else None,  # noqa: PLW1509
    )
    mav_port, can_port = _ports_line(proc, f"{name} target" + (f" (QEMU {machine})" if machine else ""), workdir)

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

    return QemuTarget(proc, mav_port, can_port, name, workdir)
