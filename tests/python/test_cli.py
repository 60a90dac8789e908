"""Command line: JSON shape, bad input (clear message, exit 2, no traceback), dispatch."""

import json
import subprocess
import sys
import types

import pytest
from auvmpc import cli

pytest.importorskip("auvmpc.native")


def test_sil_json_shape(tmp_path, capsys):
    out = tmp_path / "r.json"
    rc = cli.main(
        [
            "sil",
            "--scenario",
            "paper-current",
            "--controller",
            "dlmpc",
            "--duration",
            "25",
            "--seed",
            "3",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert doc["scenario"] == "paper-current" and doc["controller"] == "dlmpc"
    assert doc["config"]["seed"] == 3 and doc["config"]["duration"] == 25.0
    assert doc["config"]["mode"] == "rti" and doc["config"]["current_told"] is True  # the ltv preset: outer loop RTI (tuning.PRESET_LOOP_MODES)
    pe = doc["metrics"]["position_error"]
    assert set(pe) == {"max", "min", "mean", "rms", "final"} and pe["min"] <= pe["mean"] <= pe["max"]
    assert set(doc["metrics"]["axis_error"]) == {"x", "y", "z", "theta", "psi"}
    assert doc["metrics"]["hard_constraint_violations"]["total"] == 0
    assert len(doc["metrics"]["control_effort"]["mean_abs_tau"]) == 5
    assert "timing" not in doc  # kept apart: not reproducible
    timing = json.loads(out.with_suffix(".timing.json").read_text())
    assert timing["step_ms_p50"] > 0 and timing["wall_s"] > 0
    assert "position error after 20 s" in capsys.readouterr().out


def test_sil_plot_and_options(tmp_path):
    rc = cli.main(
        [
            "sil",
            "--scenario",
            "paper-none",
            "--controller",
            "tsmc",
            "--duration",
            "25",
            "--plot",
            str(tmp_path),
            "--precision",
            "float",
        ]
    )
    assert rc == 0
    assert len(list(tmp_path.glob("paper-none-tsmc-*.png"))) == 6


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["sil", "--scenario", "nope", "--controller", "dlmpc"], "unknown scenario 'nope'"),
        (["sil", "--scenario", "paper-none", "--controller", "pid"], "invalid choice: 'pid'"),
        (["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--duration", "nan"], "finite number"),
        (["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--seed", "-1"], "non-negative"),
        (
            ["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--duration", "10"],
            "nothing to measure",
        ),
        (
            ["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--precision", "half"],
            "invalid choice",
        ),
    ],
)
def test_bad_arguments_exit_2_with_a_message(argv, needle, capsys):
    try:
        rc = cli.main(argv)
    except SystemExit as exc:  # argparse
        rc = exc.code
    assert rc == 2
    assert needle in capsys.readouterr().err


def test_bad_file_in_a_subprocess_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('duration = 30.0\n[trajectory]\ntype = "spiral"\n[controller.dlmpc.outer]\nnp = 999\n')
    p = subprocess.run(
        [sys.executable, "-m", "auvmpc", "sil", "--scenario", str(bad), "--controller", "dlmpc"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert str(bad) in p.stderr and "outer.np = 999: expected an integer in 1.." in p.stderr
    assert "DIMENSION" in p.stderr


def test_monitor_dispatch(monkeypatch):
    seen = {}
    fake = types.ModuleType("auvmpc.monitor")
    fake.main = lambda argv: seen.setdefault("argv", argv) and 0
    monkeypatch.setitem(sys.modules, "auvmpc.monitor", fake)
    import auvmpc

    monkeypatch.setattr(auvmpc, "monitor", fake, raising=False)
    assert cli.main(["monitor", "--port", "14550"]) == 0
    assert seen["argv"] == ["--port", "14550"]


def test_monitor_unreachable_vehicle_is_a_clear_error(capsys):
    # The real monitor, pointed at a port nobody listens on: a message and a non-zero exit.
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = cli.main(["monitor", "--connect", f"tcp:127.0.0.1:{port}", "--once"])
    assert rc != 0
    err = capsys.readouterr().err
    assert f"127.0.0.1:{port}" in err and "Traceback" not in err


def test_table_prints_paper_values(capsys):
    rc = cli.main(["table", "--duration", "22", "--no-progress"])
    assert rc == 0
    out = capsys.readouterr().out
    for n in (2, 3, 4):
        assert f"Table {n}" in out
    assert "0.2201" in out and "0.3019" in out  # the paper's numbers beside ours
    assert "Targets:" in out
    # the baselines on the designed MPC's actuator, and the target lines against both TSMCs
    assert out.count("TSMC, increment bound") >= 3 and "conventional MPC, ltv, increment bound" in out
    assert "TSMC without an increment bound, as in the paper" in out and "TSMC given the same increment bound" in out


def test_table_marks_comparisons_apart_from_targets():
    from auvmpc import cli

    assert cli._mark({"met": False}) == "MISSED"  # a target (the default)
    assert cli._mark({"met": False, "target": False}) == "no (comparison only)"
    assert cli._mark({"met": True, "target": False}) == "ok"
    assert cli._word({"met": False, "target": True}) == "**missed**"
    assert cli._word({"met": False, "target": False}).startswith("not met")
