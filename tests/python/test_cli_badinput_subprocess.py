"""Bad input as a person types it: `python -m auvmpc sil ...` and `python -m hil_sim ...` as real
processes. Every case gets one line on stderr naming the file or option, the key, the value and the
expected range, exit status 2, no traceback, and nothing written outside the folders given (the
scenario's folder, the output folder; the working directory stays empty).

The cases: each input the reliability review found ending in a traceback (a full disk for --json
and --tlog, values that overflow, NaN the plant, break the float firmware's path planner or the
ODOMETRY packing, a TOML file nested thousands deep, a scenario name that is too long or climbs out
of the --plot folder) or accepted though meaningless (a duration of 1e-300 s, an ESC rate of 0, a
thruster lag of 1e308 s, a navigation rate of 1e-300 Hz), then more of the same kind found by
probing every scenario key with 1e308, -1e308, 1e-300, NaN, inf, 0, -1, strings and wrong types.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "host" / "auvmpc" / "scenarios" / "paper-current.toml").read_text().replace(
    "metric_start = 20.0", "metric_start = 1.0")
NAV = PAPER + "\n[navigation]\nposition_sigma = [0.05, 0.05]\nrate_hz = 20.0\nlatency = 0.0\n"
WAY = """name = "way"
duration = 30.0
metric_start = 1.0
[trajectory]
type = "waypoints"
points = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]
speed = 0.5
"""
CAMPAIGN = """[campaign]
name = "c"
scenarios = ["paper-none"]
duration = 21.0
[[controller]]
name = "tsmc"
"""
SIL = ["auvmpc", "sil", "--scenario", "@S", "--controller", "dlmpc", "--duration", "2"]
HIL_POSIX = ["hil_sim", "--target", "posix", "--scenario", "@S", "--duration", "2"]
HIL_SIL = ["hil_sim", "--target", "sil", "--scenario", "@S", "--duration", "2"]


def _sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new)


# (id, argv with @S = the scenario file and @O = the output folder, scenario text, words of the line)
CASES = [
    # the inputs that ended in a traceback
    ("json-full-disk", SIL + ["--json", "/dev/full"], PAPER, ["--json /dev/full", "No space left"]),
    ("hil-json-full-disk", HIL_SIL + ["--json", "/dev/full"], PAPER, ["--json /dev/full", "No space left"]),
    ("hil-tlog-full-disk", HIL_POSIX + ["--tlog", "/dev/full"], PAPER, ["--tlog /dev/full", "No space left"]),
    ("random_sigma-9.9", SIL, _sub(PAPER, "random_sigma = 0.0", "random_sigma = 9.9"),
     ["disturbance.random_sigma", "9.9", "m/s"]),
    ("d_quad-1e308", SIL, _sub(PAPER, "[plant]\n", "[plant]\nvehicle.d_quad = [1e308, 1.0, 1.0, 1.0, 1.0]\n"),
     ["plant.vehicle.d_quad", "1e+308", "expected"]),
    ("nav-latency-1e308", SIL, _sub(NAV, "latency = 0.0", "latency = 1e308"), ["navigation.latency", "1e+308", " s "]),
    ("hil-position_sigma-1e300", HIL_POSIX, _sub(NAV, "position_sigma = [0.05, 0.05]", "position_sigma = [1e300, 0.05]"),
     ["navigation.position_sigma", "1e+300", " m "]),
    ("hil-waypoint-speed-1e308", HIL_POSIX, _sub(WAY, "speed = 0.5", "speed = 1e308"), ["trajectory.speed", "1e+308"]),
    ("hil-waypoint-accel-1e-300", HIL_POSIX, WAY + "accel = 1e-300\n", ["trajectory.accel", "1e-300"]),
    ("toml-nested-5000", SIL, PAPER + "\n[controller.mpc]\nx = " + "[" * 5000 + "]" * 5000 + "\n",
     ["nested too deep", "16"]),
    ("name-300-plot", SIL + ["--plot", "@O/plots"], _sub(PAPER, 'name = "paper-current"', f'name = "{"a" * 300}"'),
     ["'name'", "64"]),
    ("name-dotdot-plot", SIL + ["--plot", "@O/plots"], _sub(PAPER, 'name = "paper-current"', 'name = "../../escaped"'),
     ["'name'", "../../escaped"]),
    ("name-dotdot-missing-plot", SIL + ["--plot", "@O/plots"],
     _sub(PAPER, 'name = "paper-current"', 'name = "../nosuch/x"'), ["'name'", "../nosuch/x"]),
    ("hil-name-dotdot-plot", HIL_SIL + ["--plot", "@O/plots"],
     _sub(PAPER, 'name = "paper-current"', 'name = "../../escaped"'), ["'name'", "../../escaped"]),
    # accepted though meaningless
    ("duration-1e-300", SIL[:-1] + ["1e-300"], PAPER.replace("metric_start = 1.0", "metric_start = 0.0"),
     ["duration", "1e-300", "control step"]),
    ("hil-duration-1e-300", HIL_SIL[:-1] + ["1e-300"], PAPER.replace("metric_start = 1.0", "metric_start = 0.0"),
     ["duration", "1e-300", "control step"]),
    ("hil-esc-rate-0", HIL_SIL + ["--esc-rate", "0"], PAPER, ["--esc-rate 0", "Hz"]),
    ("sil-thrusters-1e308", SIL + ["--thrusters", "1e308"], PAPER, ["--thrusters 1e+308", " s "]),
    ("nav-rate_hz-1e-300", SIL, _sub(NAV, "rate_hz = 20.0", "rate_hz = 1e-300"), ["navigation.rate_hz", "1e-300", "Hz"]),
    ("hil-nav-rate_hz-1e-300", HIL_POSIX, _sub(NAV, "rate_hz = 20.0", "rate_hz = 1e-300"), ["navigation.rate_hz"]),
    # more of the same kind, found by probing (tracebacks before: OverflowError, math domain error, NaN state)
    ("x_udot--1e308", SIL, _sub(PAPER, "[plant]\n", "[plant]\nvehicle.x_udot = -1e308\n"), ["plant.vehicle.x_udot"]),
    ("w_gml-1e308", SIL, _sub(PAPER, "[plant]\n", "[plant]\nvehicle.w_gml = 1e308\n"), ["plant.vehicle.w_gml"]),
    ("d_lin-rk4-unstable", SIL, _sub(PAPER, "[plant]\n", "[plant]\nvehicle.d_lin = [1e6, 100.0, 100.0, 50.0, 50.0]\n"),
     ["plant.vehicle", "surge damping", "RK4"]),
    ("nav-attitude_sigma-1e308", HIL_SIL, NAV + "attitude_sigma = [1e308, 0.0]\n", ["navigation.attitude_sigma"]),
    ("nav-velocity_sigma-1e308", SIL, NAV + "velocity_sigma = [1e308, 0.0, 0.0]\n", ["navigation.velocity_sigma"]),
    ("random_hold-1e-300", SIL, _sub(PAPER, "random_sigma = 0.0", "random_sigma = 0.1\nrandom_hold = 1e-300"),
     ["disturbance.random_hold"]),
    ("gauss_markov-time_constant-1e308", SIL, PAPER + "\n[disturbance.gauss_markov]\ntime_constant = 1e308\n",
     ["gauss_markov.time_constant"]),
    ("hil-waypoint-point-1e308", HIL_POSIX, _sub(WAY, "[10.0, 0.0, 0.0]", "[1e308, 0.0, 0.0]"), ["trajectory.points"]),
    ("hil-waypoint-jerk-1e-300", HIL_POSIX, WAY + "jerk = 1e-300\n", ["trajectory.jerk"]),
    ("hil-station-psi-1e308", HIL_POSIX, _sub(WAY, 'type = "waypoints"\npoints = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]\nspeed = 0.5',
                                              'type = "station"\npsi = 1e308'), ["trajectory.psi"]),
    ("controller-vehicle-m-1e308", SIL, PAPER + "\n[controller.vehicle]\nm = 1e308\n", ["controller.vehicle.m"]),
    ("hil-step-timeout-0", HIL_SIL + ["--step-timeout", "0"], PAPER, ["--step-timeout 0"]),
    ("hil-thruster-tau-1e308", HIL_SIL + ["--thruster-tau", "1e308"], PAPER, ["--thruster-tau 1e+308"]),
    # the same kind for campaigns
    ("campaign-out-is-a-file", ["auvmpc", "campaign", "@S", "--out", "@S", "--no-progress"], CAMPAIGN,
     ["--out", "is a file"]),
    ("campaign-out-under-a-file", ["auvmpc", "campaign", "@S", "--out", "@S/sub", "--no-progress"], CAMPAIGN,
     ["--out", "is a file"]),
    ("campaign-duration-1e308", ["auvmpc", "campaign", "@S", "--out", "@O/c", "--no-progress"],
     CAMPAIGN.replace("duration = 21.0", "duration = 1e308"), ["duration 1e+308", "plant steps", "at most"]),
    ("campaign-count-1e12", ["auvmpc", "campaign", "@S", "--out", "@O/c", "--no-progress"],
     CAMPAIGN + "[sample]\ncount = 1000000000000\n", ["1e+12 runs", "at most 1000000"]),
    ("campaign-thrusters-1e308", ["auvmpc", "campaign", "@S", "--out", "@O/c", "--no-progress"],
     CAMPAIGN.replace("duration = 21.0", "duration = 21.0\nthrusters = 1e308"), ["campaign.thrusters", "1e+308"]),
    ("campaign-workers-100000", ["auvmpc", "campaign", "@S", "--out", "@O/c", "--workers", "100000"], CAMPAIGN,
     ["--workers", "per core"]),
    ("campaign-spec-nested-3000", ["auvmpc", "campaign", "@S", "--out", "@O/c", "--no-progress"],
     CAMPAIGN + "[sample]\ncount = " + "[" * 3000 + "]" * 3000 + "\n", ["nested too deep"]),
]


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file()}


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_gives_one_line_and_exit_2(tmp_path: Path, case) -> None:
    _, argv, text, words = case
    given = tmp_path / "in"
    out = tmp_path / "out"
    cwd = tmp_path / "cwd"
    for d in (given, out, cwd):
        d.mkdir()
    scenario = given / "s.toml"
    scenario.write_text(text, encoding="utf-8")
    args = [a.replace("@S", str(scenario)).replace("@O", str(out)) for a in argv]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "host"), str(ROOT)])}
    before = _files(Path("/dev")) if any("/dev/full" in a for a in args) else None
    p = subprocess.run([sys.executable, "-m", *args], check=False, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert "Traceback" not in p.stderr, p.stderr[-3000:]
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1, p.stderr
    for w in words:
        assert w in lines[0], lines[0]
    # nothing written outside the output folder: not in the working directory, not beside the folders
    assert not any(cwd.iterdir()), list(cwd.iterdir())
    assert {p for p in _files(tmp_path) if out not in p.parents} == {scenario}
    if before is not None:
        assert _files(Path("/dev")) == before  # no /dev/full.timing.json


def test_figure_file_stems_stay_in_the_plot_folder(tmp_path: Path) -> None:
    """The figures' file names come from a run's label: whatever it holds, they land in the folder."""
    from auvmpc.plots import STEM_MAX, file_stem

    for label in ("../../escaped", "a/b\\c", "." * 5, "x" * 300, "", "ok-name_1.2+3"):
        stem = file_stem(label)
        assert stem and len(stem) <= STEM_MAX
        assert (tmp_path / f"{stem}-tracking.png").resolve().parent == tmp_path.resolve()
    assert file_stem("ok-name_1.2+3") == "ok-name_1.2+3"
