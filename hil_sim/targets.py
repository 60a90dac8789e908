"""The simulation targets: one table, read by hil_sim (cli, runner, firmware),
the SITL (hil_sim.sitl) and the campaign engine (auvmpc.campaign).

A target is where the controller of a lockstep run lives:

* ``sil``: in process (the C library through cffi), the reference HIL is
  compared with;
* ``posix``: the POSIX firmware as a host process (build/posix);
* ``qemu``: the Cortex-M4F image on QEMU's ``mps2-an386`` board, started by
  the board's runner script, its UARTs as TCP servers;
* ``stm32f405``: the STM32F405 board's image on QEMU's ``netduinoplus2``,
  through the same runner (``--machine``).

Adding a target is one :class:`TargetSpec` entry in :data:`TARGETS` (a
board under QEMU: its machine, ELF, runner and make target; docs/contributing.md):
the command lines' choices, the runner, the SITL and the campaign engine take
it from here. This module imports nothing heavy (no cffi, python-can), so
that a command line can list the targets cheaply.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import HilError

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class TargetSpec:
    """How to build and launch one target.

    kind: ``inprocess`` (no firmware), ``process`` (a host executable taking
    ``--mavlink-port 0 --can-port 0 --storage FILE``) or ``qemu`` (a runner
    script that starts QEMU on ``machine`` with ``elf`` and takes the same
    command line, printing the same first line).
    """

    name: str
    kind: str
    summary: str  # one line for --help
    make: str | None = None  # the make target that builds it
    # the firmware by precision: a path, or (for process targets) the line of
    # build/hil/fw-path that `make hil-fw` writes
    artifacts: dict[str, Path] = field(default_factory=dict)
    precisions: tuple[str, ...] = ("float",)
    machine: str | None = None  # QEMU -M
    runner: Path | None = None  # QEMU: the board's runner script
    runner_args: tuple[str, ...] = ()  # QEMU: extra arguments of the runner
    storage_name: str = "fw.storage"  # the storage file's name in a state folder
    counts_cost: bool = False  # instructions counted deterministically (QEMU -icount shift=0: PIL cost)
    firmware_kind: str = "executable"  # what --firmware names: "executable" or "ELF"
    sitl: bool = False  # python -m hil_sim sitl --target NAME
    campaign: str | None = None  # the campaign backend name that runs through it (None: not offered)

    @property
    def has_firmware(self) -> bool:
        return self.kind != "inprocess"

    def check_precision(self, precision: str) -> None:
        if precision not in self.precisions:
            raise HilError(f"target {self.name}: precision {precision!r} is not built; expected one of "
                           f"{', '.join(self.precisions)}", "bad_input")

    def build(self) -> None:
        """Run the make target that builds the firmware (quiet); HilError with make's output on failure."""
        if self.make is None:
            return
        r = subprocess.run(["make", "-s", self.make], cwd=REPO, capture_output=True, text=True, check=False)
        if r.returncode != 0:
            raise HilError(f"`make {self.make}` failed:\n{r.stdout}{r.stderr}", "setup")

    def find_firmware(self, build: bool = True, precision: str = "float") -> Path:
        """The firmware of that precision, built first (build=True)."""
        from . import firmware

        self.check_precision(precision)
        if self.kind == "process":
            return firmware.find_posix_firmware(build=build, precision=precision)
        if build:
            self.build()
        path = self.artifacts.get(precision)
        if path is None or not path.is_file():
            raise HilError(f"target {self.name}: no firmware {path} (`make {self.make}` builds it)", "setup")
        return path

    def start(self, firmware: str | Path | None = None, storage: Path | None = None,
              precision: str = "float", mavlink_port: int = 0, udp_out: str | None = None,
              die_with_parent: bool = False) -> Any:
        """Start the firmware on free 127.0.0.1 ports: a hil_sim.firmware.Target.

        storage: the storage file (None: a fresh one in a temporary folder);
        mavlink_port / udp_out: the process target serves ground stations
        itself (the SITL), a QEMU board has one MAVLink UART (always a free port);
        die_with_parent: the firmware gets SIGTERM when this process dies (the SITL)."""
        from . import firmware as fwmod

        if self.kind == "inprocess":
            raise HilError(f"target {self.name} runs in process: nothing to start", "setup")
        self.check_precision(precision)
        if self.kind == "process":
            fw = Path(firmware) if firmware else None
            return fwmod.start_posix(fw, storage=storage, precision=precision, mavlink_port=mavlink_port,
                                     udp_out=udp_out, name=self.name, die_with_parent=die_with_parent)
        elf = Path(firmware) if firmware else self.find_firmware(build=True, precision=precision)
        assert self.runner is not None
        return fwmod.start_qemu(elf, self.runner, runner_args=self.runner_args, storage=storage,
                                name=self.name, machine=self.machine, die_with_parent=die_with_parent)


_M4 = REPO / "firmware" / "ports" / "mps2-an386"

#: Every target, by name. The first with a firmware is the default of the command lines.
TARGETS: dict[str, TargetSpec] = {
    spec.name: spec
    for spec in (
        TargetSpec(
            name="posix", kind="process", make="hil-fw", precisions=("float", "double"),
            summary="the POSIX firmware as a host process (build/posix/auvmpc-fw; double: build/hil/auvmpc-fw-double)",
            sitl=True, campaign="hil"),
        TargetSpec(
            name="qemu", kind="qemu", make="firmware", precisions=("float",),
            summary="the Cortex-M4F ELF on QEMU's mps2-an386 board (build/mps2-an386/auvmpc-fw.elf)",
            artifacts={"float": REPO / "build" / "mps2-an386" / "auvmpc-fw.elf"}, machine="mps2-an386",
            runner=_M4 / "tools" / "qemu_run.py", storage_name="board.storage", counts_cost=True,
            firmware_kind="ELF", sitl=True),
        # The STM32F405 board on QEMU's netduinoplus2 (firmware/ports/stm32f405, mk/board.mk): the same
        # runner with the board's machine; its make target and image come with the board's port.
        TargetSpec(
            name="stm32f405", kind="qemu", make="stm32f405-fw", precisions=("float",),
            summary="the STM32F405 image on QEMU's netduinoplus2 (build/stm32f405/auvmpc-fw-qemu.elf)",
            artifacts={"float": REPO / "build" / "stm32f405" / "auvmpc-fw-qemu.elf"}, machine="netduinoplus2",
            runner=_M4 / "tools" / "qemu_run.py", runner_args=("--machine", "netduinoplus2"),
            storage_name="board.storage", counts_cost=True, firmware_kind="ELF"),
        TargetSpec(
            name="sil", kind="inprocess", precisions=("float", "double"),
            summary="the in-process reference: the C controller through cffi, given what the firmware is given"),
    )
}

DEFAULT = "posix"
#: The in-process target that HIL runs are compared with (hil_sim --parity).
REFERENCE = "sil"


def get(name: str) -> TargetSpec:
    """The target of that name; ValueError naming the choices."""
    try:
        return TARGETS[name]
    except KeyError:
        raise ValueError(f"target: expected one of {', '.join(TARGETS)}, got {name!r}") from None


def names(**having: Any) -> tuple[str, ...]:
    """The targets' names, those whose fields equal the given values (names(sitl=True))."""
    return tuple(n for n, s in TARGETS.items() if all(getattr(s, k) == v for k, v in having.items()))


def campaign_backends() -> dict[str, str]:
    """Campaign backend name -> target name, for the targets a campaign can run through."""
    return {s.campaign: s.name for s in TARGETS.values() if s.campaign}


def help_text(choices: tuple[str, ...] | None = None) -> str:
    """One line per target for an argparse --target help."""
    return "; ".join(f"{n}: {TARGETS[n].summary}" for n in (choices or tuple(TARGETS)))
