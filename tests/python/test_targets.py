"""The target registry (hil_sim/targets.py): one table that hil_sim's command
line and runner, the SITL and the campaign engine take their targets from.

A new entry (here a second name for the POSIX firmware) is a choice of both
command lines and runs a lockstep HIL run without any other change; no
selection module names a target by string any more."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
from hil_sim import targets

ROOT = Path(__file__).resolve().parents[2]
SELECTION = ["hil_sim/cli.py", "hil_sim/runner.py", "hil_sim/sitl.py", "host/auvmpc/campaign.py",
             "host/auvmpc/campaign_cli.py", "host/auvmpc/campaign_report.py"]


@pytest.fixture
def extra_target(monkeypatch):
    entry = dataclasses.replace(targets.TARGETS["posix"], name="posix-copy", summary="a second name for posix",
                                campaign="hil-copy")
    monkeypatch.setitem(targets.TARGETS, "posix-copy", entry)
    return entry


def test_every_entry_is_complete() -> None:
    for name, spec in targets.TARGETS.items():
        assert spec.name == name and spec.kind in ("inprocess", "process", "qemu") and spec.summary
        assert spec.precisions and set(spec.precisions) <= {"float", "double"}
        if spec.kind == "qemu":
            assert spec.machine and spec.runner is not None and spec.runner.is_file(), name
            assert spec.make and spec.artifacts.get("float") is not None, name
            assert spec.firmware_kind == "ELF"
        if spec.kind == "process":
            assert spec.make
    assert targets.get(targets.DEFAULT).has_firmware
    assert not targets.get(targets.REFERENCE).has_firmware
    with pytest.raises(ValueError, match="expected one of " + ", ".join(targets.TARGETS)):
        targets.get("nonesuch")


def test_the_command_lines_offer_a_new_entry(extra_target) -> None:
    from hil_sim import cli, sitl

    assert cli.build_parser().parse_args(["--target", "posix-copy", "--scenario", "paper-none"]).target == "posix-copy"
    assert sitl.build_parser().parse_args(["--target", "posix-copy"]).target == "posix-copy"
    assert "posix-copy" in targets.campaign_backends().values()
    with pytest.raises(SystemExit):
        sitl.build_parser().parse_args(["--target", "sil"])  # in process: no SITL


def test_the_campaign_backends_come_from_the_registry() -> None:
    from auvmpc import campaign

    assert campaign.TARGET_BACKENDS == targets.campaign_backends() == {"hil": "posix"}
    assert campaign.BACKENDS == ("sil", "hil")


def test_no_selection_module_names_a_target_by_string() -> None:
    literal = re.compile(r"""["'](qemu|mps2[-\w]*|stm32\w*)["']|== *["'](posix|sil|hil)["']""")
    bad = []
    for rel in SELECTION:
        for n, line in enumerate((ROOT / rel).read_text().splitlines(), 1):
            if literal.search(line.split("#")[0]):
                bad.append(f"{rel}:{n}: {line.strip()}")
    assert not bad, "targets chosen by string outside hil_sim/targets.py:\n" + "\n".join(bad)


@pytest.mark.usefixtures("posix_fw")
def test_a_new_entry_runs_a_lockstep_run(extra_target) -> None:
    from auvmpc import scenarios
    from hil_sim.runner import HilConfig, run

    r = run(scenarios.load("paper-none"), HilConfig(target="posix-copy", duration=2.0))
    assert r.error is None, r.error
    assert r.config["target"] == "posix-copy" and r.steps_done == round(2.0 / scenarios.load("paper-none").dt)
    assert r.link["can"]["raw_commands"] >= r.steps_done  # one per step, and the set-up ODOMETRY's
