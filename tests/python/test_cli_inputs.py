"""Bad inputs of the two command lines: each gets one line on stderr and exit
status 2, checked before anything is allocated or started: no traceback, no 149 GiB allocation, no
firmware process left behind, no run that "succeeds" with NaN metrics.

In process (the CLIs' main()), so that each case costs milliseconds; a firmware process would be a
child of this one, and none is started (checked).
"""

from __future__ import annotations

import math
import multiprocessing
import re
from pathlib import Path

import pytest
from auvmpc import cli as host_cli

from hil_sim import cli as hil_cli

PAPER = (Path(__file__).resolve().parents[2] / "host" / "auvmpc" / "scenarios" / "paper-current.toml").read_text()


def _scenario(tmp_path: Path, old: str, new: str) -> str:
    assert old in PAPER
    p = tmp_path / "bad.toml"
    p.write_text(PAPER.replace(old, new), encoding="utf-8")
    return str(p)


def _expect_one_line(capsys, rc: int, *words: str) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


SCENARIO_CASES = [
    # (old text, new text, words the message must hold)
    ("duration = 200.0", "duration = 1e9", ("duration", "plant steps", "at most")),
    ("duration = 200.0", "duration = 1e300", ("duration", "plant steps")),
    ("dt = 0.05", "dt = 1e-300", ("plant.dt", "1e-300")),
    ("current_ned = [0.15, 0.15, 0.0]", "current_ned = [1e30, 0.15, 0.0]", ("current_ned", "1e+30", "m/s")),
    ("random_sigma = 0.0", "random_sigma = 1e300", ("random_sigma", "1e+300")),
    ("eta = [0.0, 5.0, 0.0, 0.0, 0.0]", "eta = [1e300, 5.0, 0.0, 0.0, 0.0]", ("initial.eta", "1e+300")),
    ("nu = [0.0, 0.0, 0.0, 0.0, 0.0]", "nu = [0.0, 0.0, 0.0, 0.0, 1e9]", ("initial.nu",)),
    ("radius = 10.0", "radius = 1e300", ("trajectory.radius", "1e+300")),
]


@pytest.mark.parametrize("old,new,words", SCENARIO_CASES, ids=[c[1].split("=")[0].strip() + "=" + c[1].split("=")[1].strip()[:8] for c in SCENARIO_CASES])
def test_host_cli_bad_scenario_values(tmp_path, capsys, old, new, words):
    rc = host_cli.main(["sil", "--scenario", _scenario(tmp_path, old, new), "--controller", "dlmpc"])
    line = _expect_one_line(capsys, rc, *words)
    assert "bad.toml" in line


@pytest.mark.parametrize("old,new,words", SCENARIO_CASES[:6], ids=[c[1][:16] for c in SCENARIO_CASES[:6]])
def test_hil_cli_bad_scenario_values(tmp_path, capsys, old, new, words):
    rc = hil_cli.main(["--target", "posix", "--scenario", _scenario(tmp_path, old, new)])
    _expect_one_line(capsys, rc, *words)
    assert not multiprocessing.active_children()


def test_host_cli_duration_option_too_long(capsys):
    rc = host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--duration", "1e9"])
    _expect_one_line(capsys, rc, "1e+09", "plant steps")


def test_host_cli_outputs(tmp_path, capsys):
    folder = tmp_path / "a_folder"
    folder.mkdir()
    rc = host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--json", str(folder)])
    _expect_one_line(capsys, rc, "--json", "is a folder")
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    rc = host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--plot", str(a_file)])
    _expect_one_line(capsys, rc, "--plot", "is a file")
    rc = host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc", "--plot", str(a_file / "sub")])
    _expect_one_line(capsys, rc, "--plot", "is a file")


def test_hil_cli_outputs_firmware_and_gcs(tmp_path, capsys):
    folder = tmp_path / "f"
    folder.mkdir()
    for opt in ("--json", "--tlog"):
        rc = hil_cli.main(["--scenario", "paper-none", opt, str(folder)])
        _expect_one_line(capsys, rc, opt, "is a folder")
    script = tmp_path / "fw.sh"
    script.write_text("#!/bin/sh\nexit 0\n")
    script.chmod(0o755)
    rc = hil_cli.main(["--scenario", "paper-none", "--firmware", str(script)])
    _expect_one_line(capsys, rc, "--firmware", "not an ELF")
    rc = hil_cli.main(["--scenario", "paper-none", "--gcs", "udpout:127.0.0.1:99999"])
    _expect_one_line(capsys, rc, "--gcs", "1..65535")
    for opt, value in (("--esc-rate", "1e300"), ("--step-timeout", "1e300"), ("--thruster-tau", "1e300")):
        rc = hil_cli.main(["--scenario", "paper-none", opt, value])
        _expect_one_line(capsys, rc, opt, "1e+300", "expected")
    assert not multiprocessing.active_children()


def test_hil_cli_without_native_build(monkeypatch, capsys):
    from hil_sim import runner

    def missing(*args, **kwargs):
        raise ImportError("No module named 'auvmpc.native._auvmpc_float'")

    monkeypatch.setattr(runner.host_sil, "build_controller", missing)
    rc = hil_cli.main(["--target", "sil", "--scenario", "paper-none", "--duration", "1"])
    _expect_one_line(capsys, rc, "native", "make native")


# ------------------------------------------------------------------ the limits table

ROOT = Path(__file__).resolve().parents[2]


def test_every_limit_is_in_the_docs() -> None:
    from auvmpc.inputcheck import OPTION_LIMITS, SCENARIO_LIMITS

    doc = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    for key, (lo, hi, unit, _) in SCENARIO_LIMITS.items():
        if key.startswith("controller.vehicle."):
            assert SCENARIO_LIMITS[key] == SCENARIO_LIMITS["plant.vehicle." + key.split(".")[-1]]
            continue
        assert f"| `{key}` | {lo:g} | {hi:g} | {unit} |" in doc, key
    for name, (lo, hi, unit, _) in OPTION_LIMITS.items():
        assert f"| {lo:g} | {hi:g} | {unit} |" in doc, name


def test_each_limit_takes_its_ends_and_refuses_beyond(tmp_path) -> None:
    from auvmpc.inputcheck import SCENARIO_LIMITS, InputError, check_limits

    def nested(key: str, v: float) -> dict:
        d: dict = {}
        cur = d
        parts = key.split(".")
        for k in parts[:-1]:
            cur = cur.setdefault(k, {})
        cur[parts[-1]] = v
        return d

    for key, (lo, hi, _, _) in SCENARIO_LIMITS.items():
        for ok in (lo, hi):
            check_limits("f.toml", nested(key, ok))
        for bad in (lo - max(abs(lo), 1.0) * 1e-3, hi + max(abs(hi), 1.0) * 1e-3, math.nan, math.inf):
            with pytest.raises(InputError, match=rf"f\.toml: key '{re.escape(key)}' = .*: expected"):
                check_limits("f.toml", nested(key, bad))
        with pytest.raises(InputError):  # a list is checked element by element
            check_limits("f.toml", nested(key, [lo, hi + max(abs(hi), 1.0)]))


def test_builtin_scenarios_are_within_the_limits() -> None:
    from auvmpc import scenarios
    from auvmpc.inputcheck import check_scenario

    for name in scenarios.builtin_names():
        check_scenario(scenarios.load(name))  # raises InputError otherwise


def test_rk4_stability_of_the_plant() -> None:
    from auvmpc import scenarios

    base = {"duration": 30.0, "metric_start": 1.0, "trajectory": {"type": "spiral"}}
    scenarios.from_dict({**base, "plant": {"vehicle": {"d_quad": [2000.0, 200.0, 200.0, 100.0, 100.0]}}})
    with pytest.raises(scenarios.ScenarioError, match="surge damping.*RK4"):
        scenarios.from_dict({**base, "plant": {"vehicle": {"d_quad": [5000.0, 200.0, 200.0, 100.0, 100.0]}}})
    with pytest.raises(scenarios.ScenarioError, match="pitch oscillates"):
        scenarios.from_dict({**base, "plant": {"vehicle": {"w_gml": 1e7}}})
    with pytest.raises(scenarios.ScenarioError, match=r"plant\.vehicle\.x_udot' = -1851: .*at most 10 times"):
        scenarios.from_dict({**base, "plant": {"vehicle": {"x_udot": -1851.0}}})
    scenarios.from_dict({**base, "plant": {"vehicle": {"x_udot": -1850.0}}})
    # a smaller plant step makes the same vehicle fine
    scenarios.from_dict({**base, "plant": {"dt": 0.01, "vehicle": {"d_quad": [5000.0, 200.0, 200.0, 100.0, 100.0]}}})


def test_trajectory_limits_are_the_firmwares_parameter_ranges() -> None:
    """The trajectory keys the firmware carries as parameters: the host's range is the firmware's, so
    a scenario SIL takes is one the firmware takes too."""
    from auvmpc.inputcheck import SCENARIO_LIMITS

    from hil_sim.fwview import app_lib, parameter_table
    from hil_sim.runner import _PARAM_KEYS

    ffi, lib = app_lib()
    table = {d.name: d for d in parameter_table()}
    # the units live with the doc tools (params.h: AUVMPC_PARAMS_DESC): the generated table's column
    doc = (Path(__file__).resolve().parents[2] / "docs" / "parameters.md").read_text()
    units = {m.group(1): m.group(2).strip() for m in re.finditer(r"^\| \d+ \| `(\w+)` \|(?:[^|]*\|){4}([^|]*)\|", doc, re.M)}
    for name, key in _PARAM_KEYS.items():
        c = lib.auvmpc_params_def(table[name].index)
        lo, hi, unit, why = SCENARIO_LIMITS[key.split("[")[0]]
        assert name in why or name.startswith("SPI_C") or name == "SPI_Z0", (name, why)
        assert lo >= c.min - 1e-6 * max(1.0, abs(c.min)) and hi == pytest.approx(c.max, rel=1e-6), (name, lo, hi)
        assert unit == units[name], name


def test_hil_refuses_what_the_firmware_would_before_starting_it(tmp_path, capsys) -> None:
    bad = tmp_path / "q.toml"
    bad.write_text(PAPER + "\n[controller.dlmpc]\nouter.q = [1e10, 1.0, 1.0, 1.0, 1.0]\n", encoding="utf-8")
    rc = hil_cli.main(["--target", "posix", "--scenario", str(bad)])
    _expect_one_line(capsys, rc, "controller.dlmpc.outer.q[0]", "1e+10", "MPC_O_Q_X", "the firmware's range")
    assert not multiprocessing.active_children()


def test_hil_refuses_a_mission_item_beyond_the_firmwares_fence(tmp_path, capsys) -> None:
    way = tmp_path / "far.toml"
    way.write_text('name = "far"\nduration = 30.0\nmetric_start = 1.0\n[trajectory]\ntype = "waypoints"\n'
                   'points = [[0.0, 0.0, 0.0], [1000.5, 0.0, 0.0]]\nspeed = 0.5\n', encoding="utf-8")
    rc = hil_cli.main(["--target", "posix", "--scenario", str(way)])
    _expect_one_line(capsys, rc, "far.toml", "trajectory.points", "1000.5 m", "MIS_MAX_DIST")


def test_a_diverging_run_is_one_line_and_exit_1(monkeypatch, capsys) -> None:
    """A scenario within every limit whose closed loop still blows up: one line, exit 1 (not 2: the input
    was fine), no traceback; any other ValueError is a bug and still raises."""
    from auvmpc import sil

    def blow_up(*args, **kwargs):
        raise ValueError("eta: contains NaN or Inf")

    monkeypatch.setattr(sil, "run", blow_up)
    rc = host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc"])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 1 and len(lines) == 1 and "diverged" in lines[0] and "NaN" in lines[0], err

    def bug(*args, **kwargs):
        raise ValueError("something else")

    monkeypatch.setattr(sil, "run", bug)
    with pytest.raises(ValueError, match="something else"):
        host_cli.main(["sil", "--scenario", "paper-none", "--controller", "dlmpc"])


def test_navigation_spec_refuses_what_it_cannot_represent() -> None:
    """Used directly (not through a scenario, whose limits come first), the navigation spec still names a
    rate or latency that would overflow its step counts instead of raising OverflowError."""
    from auvmpc.navigation import NavigationSpec

    for t in ({"latency": 1e308}, {"rate_hz": 1e-300}, {"latency": math.inf}):
        with pytest.raises(ValueError) as e:
            NavigationSpec.from_table(t, 0.05)
        assert e.value.args[0] in t and len(e.value.args) == 3
