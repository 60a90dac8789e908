"""A HIL run whose ODOMETRY the firmware refuses stops naming the refusal (the message, the
firmware's own counter of refused ODOMETRY, what was sent), not as a wedged firmware; a firmware
that takes the ODOMETRY and does not answer is still called wedged.

The refused ODOMETRY is a real one: from t = FAULT_US on, the runner's ODOMETRY carries a north
position beyond the firmware's navigation limit (1e5 m), which the firmware drops and counts.
"""

from __future__ import annotations

import json
import os
import signal
import threading
from pathlib import Path

import pytest

from hil_sim import cli, runner
from hil_sim.firmware import find_posix_firmware

FAULT_US = 2_000_000  # t = 2 s
SCENARIO = (Path(__file__).resolve().parents[2] / "host" / "auvmpc" / "scenarios" / "paper-current.toml").read_text()


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


def _scenario(tmp_path: Path) -> str:
    p = tmp_path / "short.toml"
    p.write_text(SCENARIO.replace("metric_start = 20.0", "metric_start = 1.0"), encoding="utf-8")
    return str(p)


def _run(fw: str, tmp_path: Path, capsys) -> tuple[int, dict, str]:
    out = tmp_path / "run.json"
    rc = cli.main(["--target", "posix", "--firmware", fw, "--scenario", _scenario(tmp_path), "--duration", "4",
                   "--step-timeout", "0.5", "--json", str(out)])
    return rc, json.loads(out.read_text()), capsys.readouterr().err


def test_refused_odometry_is_named_as_a_refusal(fw, tmp_path, monkeypatch, capsys) -> None:
    orig = runner._Link.odometry

    def odometry(self, t_us, eta, nu):
        if t_us >= FAULT_US:
            eta = eta.copy()
            eta[0] = 2.0e5  # m: beyond the firmware's navigation limit
        orig(self, t_us, eta, nu)

    monkeypatch.setattr(runner._Link, "odometry", odometry)
    rc, doc, err = _run(fw, tmp_path, capsys)
    assert rc == 1
    assert doc["error_kind"] == "odometry_refused", doc["error"]
    step = FAULT_US // 50_000
    assert f"no RawCommand came for step {step}" in doc["error"]
    assert "refused the ODOMETRY" in doc["error"] and "odometry_rejected 0 -> 1" in doc["error"]
    assert "200000" in doc["error"]  # what was sent
    assert "wedged" not in doc["error"]
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "refused the ODOMETRY" in lines[0] and "Traceback" not in err


def test_silent_firmware_is_still_called_wedged(fw, tmp_path, monkeypatch, capsys) -> None:
    orig = runner._Link.odometry
    done = []

    def odometry(self, t_us, eta, nu):
        orig(self, t_us, eta, nu)
        if t_us == FAULT_US and not done:
            done.append(True)
            pid = self.target.proc.pid
            os.kill(pid, signal.SIGSTOP)  # it has the ODOMETRY and does not answer ...
            threading.Timer(1.0, lambda: os.kill(pid, signal.SIGCONT)).start()  # ... until hil_sim gave up

    monkeypatch.setattr(runner._Link, "odometry", odometry)
    rc, doc, _ = _run(fw, tmp_path, capsys)
    assert rc == 1
    assert doc["error_kind"] == "timeout", doc["error"]
    assert "not a refusal" in doc["error"] and "wedged" in doc["error"]
