"""The C reference module (auvmpc/reference.h) as SIL and HIL fly it, and [navigation].

* the spiral the host SIL flies is the old Python generator's bit for bit
  (tests/python/oracle_trajectories.py, the code of the paper tables);
* paths over seeded random waypoint sets stay within their speed,
  acceleration, jerk, yaw- and pitch-rate limits (double and float builds);
* the leash holds the reference when the vehicle lags (a SIL run whose
  controller cannot reach the path's speed);
* HIL through the POSIX firmware of a waypoint scenario with navigation
  noise: the firmware's commands equal the host's (target sil) at every
  control step (the same reference, the same noisy ODOMETRY); a station too;
* [navigation]: rate, latency, seeded noise; bad values named in one line.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path as FsPath

import numpy as np
import oracle_trajectories as oracle
import pytest
from auvmpc import scenarios, sil
from auvmpc.navigation import REALISTIC
from auvmpc.scenarios import ScenarioError
from auvmpc.trajectories import Path, Spiral

# ------------------------------------------------------------------- spiral


@pytest.mark.parametrize("kw", [{}, {"radius": 4.0, "omega": -0.2, "z_rate": 0.1, "center": (3.0, -2.0, 1.0)},
                                {"radius": 0.0, "omega": 0.03, "z_rate": 0.2}])
def test_spiral_is_the_old_generator_bit_for_bit(kw) -> None:
    new, old = Spiral(**kw), oracle.Spiral(**kw)
    rng = np.random.default_rng(3)
    for t in [0.0, 0.5, 104.7, *rng.uniform(0, 400, 60)]:
        assert np.array_equal(new.eta(float(t)), old.eta(float(t)))
        for a, b in zip(new.eta_rates(float(t)), old.eta_rates(float(t))):
            assert np.array_equal(a, b)
        psi_now = float(rng.uniform(-10, 10))
        assert np.array_equal(new.horizon(float(t), 0.5, 40, psi_now), old.horizon(float(t), 0.5, 40, psi_now))


# --------------------------------------------------------------------- paths


def _random_path(rng, precision: str) -> tuple[Path, np.ndarray]:
    n = int(rng.integers(1, 9))
    pts = np.column_stack([rng.uniform(-30, 30, n), rng.uniform(-30, 30, n), rng.uniform(0, 15, n)])
    p = Path(points=pts.tolist(), speed=float(rng.uniform(0.2, 1.2)), accel=float(rng.uniform(0.05, 0.3)),
             jerk=float(rng.uniform(0.05, 0.3)), yaw_rate=float(rng.uniform(0.02, 0.1)),
             pitch_rate=float(rng.uniform(0.02, 0.1)), blend=float(rng.uniform(0, 8)),
             final_psi=float(rng.uniform(-3, 3)) if rng.random() < 0.5 else None, precision=precision)
    start = np.array([*rng.uniform(-20, 20, 2), rng.uniform(0, 10), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3)])
    p.start(start)
    return p, start


@pytest.mark.parametrize("precision", ["double", "float"])
def test_random_paths_stay_within_their_limits(precision) -> None:
    rng = np.random.default_rng(2026)
    tol = 1e-6 if precision == "double" else 2e-3
    h = 0.1
    worst = {"speed": 0.0, "accel": 0.0, "jerk": 0.0, "yaw": 0.0, "pitch": 0.0}
    for _ in range(30):
        p, start = _random_path(rng, precision)
        taus = np.arange(0.0, p.duration + 2.0, h)
        ev = [p.eval(float(t)) for t in taus]
        eta = np.array([e[0] for e in ev])
        dot = np.array([e[1] for e in ev])
        acc = np.array([e[2] for e in ev])
        speed = np.linalg.norm(dot[:, :3], axis=1)
        # the analytic rates and the finite differences of the samples (a jump would show)
        fd_speed = np.linalg.norm(np.diff(eta[:, :3], axis=0), axis=1) / h
        along = np.diff(speed) / h  # along-path acceleration
        jerk = np.diff(along) / h
        worst["speed"] = max(worst["speed"], speed.max() / p.speed, fd_speed.max() / p.speed)
        worst["accel"] = max(worst["accel"], np.linalg.norm(acc, axis=1).max() / p.accel,
                             np.abs(along).max() / p.accel)
        worst["jerk"] = max(worst["jerk"], np.abs(jerk).max() / p.jerk)
        worst["yaw"] = max(worst["yaw"], np.abs(dot[:, 4]).max() / p.yaw_rate,
                           np.abs(np.diff(eta[:, 4])).max() / h / p.yaw_rate)
        worst["pitch"] = max(worst["pitch"], np.abs(dot[:, 3]).max() / p.pitch_rate,
                             np.abs(np.diff(eta[:, 3])).max() / h / p.pitch_rate)
        assert np.abs(eta[:, 3]).max() <= 0.5 * (1 + tol)
        # starts at the pose, ends at the last point at rest with the final attitude
        assert np.allclose(eta[0], [*start[:3], np.clip(start[3], -0.5, 0.5), start[4]], atol=1e-5)
        assert np.allclose(eta[-1][:3], p.points[-1], atol=1e-3) and speed[-1] < 1e-9 and abs(eta[-1][3]) < 1e-6
        if p.final_psi is not None:
            assert abs(math.remainder(eta[-1][4] - p.final_psi, 2 * math.pi)) < 1e-4
    # the finite-difference jerk of a 0.1 s grid: within the limit, up to the grid's smoothing of corners
    assert worst["speed"] <= 1 + tol and worst["accel"] <= 1 + 1e-3 and worst["yaw"] <= 1 + 1e-3, worst
    assert worst["pitch"] <= 1 + 1e-3 and worst["jerk"] <= 1 + 0.05, worst


def test_path_corner_speed_follows_the_yaw_rate_limit() -> None:
    # a 90 degree corner, blend 5 m: arc radius 5 m, speed 0.98 * 0.04 * 5 m/s through it
    p = Path(points=[[40, 0, 0], [40, 40, 0]], speed=0.5, blend=5.0)
    p.start(np.zeros(5))
    corner = p.cdata.node[1]
    assert corner.radius == pytest.approx(5.0) and corner.v == pytest.approx(0.98 * 0.04 * 5.0)
    # a reversal cannot be an arc: stop and turn in place
    q = Path(points=[[20, 0, 0], [0, 0, 0]], speed=0.5)
    q.start(np.zeros(5))
    assert q.cdata.node[1].v == 0.0 and q.cdata.node[1].t_line - q.cdata.node[1].t_node > 0


def _write(tmp_path: FsPath, text: str, name: str = "s.toml") -> str:
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return str(f)


SURVEY = """duration = {duration}
[initial]
eta = [0.0, 0.0, 2.0, 0.0, 0.0]
[trajectory]
type = "waypoints"
points = [[0, 0, 2], [20, 0, 2], [20, 10, 2], [0, 10, 2]]
speed = 0.5
{extra}
"""


def test_leash_holds_the_reference_when_the_vehicle_lags(tmp_path) -> None:
    """The controller may command at most 0.2 m/s: with the leash the reference waits within it."""
    slow = "[controller.dlmpc.outer]\nu_min = [-0.2, -0.2, -0.2, -0.05, -0.05]\nu_max = [0.2, 0.2, 0.2, 0.05, 0.05]\n"
    lags = {}
    for leash in (3.0, 0.0):
        f = _write(tmp_path, SURVEY.format(duration=120.0, extra=f"leash = {leash}\n" + slow))
        scn = scenarios.load(f)
        r = sil.run(scn, "dlmpc")
        lag = np.linalg.norm(r.log["eta"][:, :3] - r.log["eta_d"][:, :3], axis=1)
        lags[leash] = lag.max()
    # the reference runs away without the leash (0.5 vs 0.2 m/s; it slows for the corners, so the
    # vehicle catches up there), waits within it with
    assert lags[0.0] > 7.0, lags
    assert lags[3.0] < 3.0 + 1.5, lags


# --------------------------------------------------------------- navigation


NAV = "[navigation]\n" + "\n".join(
    f"{k} = {v!r}".replace("'", '"') for k, v in REALISTIC.items()) + "\n"


def test_navigation_rate_latency_and_seed(tmp_path) -> None:
    scn = scenarios.load(_write(tmp_path, SURVEY.format(duration=30.0, extra="") + NAV))
    nav = scn.navigation
    assert nav.period_steps == 2 and nav.latency_steps == 2  # 10 Hz and 0.1 s of 0.05 s steps
    a, b = nav.realize(600, 7), nav.realize(600, 7)
    assert np.array_equal(a.noise, b.noise) and not np.array_equal(a.noise, nav.realize(600, 8).noise)
    assert np.std(nav.realize(100000, 1).noise[:, 0]) == pytest.approx(0.05, rel=0.02)
    states = [np.full(5, float(i)) for i in range(12)]
    for i, s in enumerate(states):
        a.record(i, s, s)
    for i in range(4, 12):
        eta, _ = a.seen(i)
        j = (i - 2) // 2 * 2  # the newest solution taken at an even step, 0.1 s old or more
        assert np.array_equal(eta, states[j] + a.noise[j // 2, :5])
    # a run: the controller sees the noise, the current is as without it, the same seed the same run
    clean = scenarios.load(_write(tmp_path, SURVEY.format(duration=30.0, extra=""), "clean.toml"))
    r1, r2, r0 = (sil.run(s, "dlmpc") for s in (scn, scn, clean))
    assert r1.metrics == r2.metrics and r1.metrics != r0.metrics
    assert np.array_equal(r1.log["current"], r0.log["current"])
    assert r1.config["navigation"]["latency"] == pytest.approx(0.1)


@pytest.mark.parametrize("body, words", [
    ("rate_hz = 7.0", "key 'navigation.rate_hz' = 7.0: expected 1 / (a whole number of plant steps"),
    ("rate_hz = 100.0", "key 'navigation.rate_hz' = 100.0: expected 1 / (a whole number"),
    ("latency = 0.07", "key 'navigation.latency' = 0.07: expected a whole number of plant steps"),
    ("position_sigma = [0.1]", "key 'navigation.position_sigma' = [0.1]: expected a list of 2 finite numbers"),
    ("velocity_sigma = [0.1, -0.1, 0.0]", "key 'navigation.velocity_sigma' = [0.1, -0.1, 0.0] (element -0.1): expected 0 to"),
    ("depth_sigma = -1.0", "key 'navigation.depth_sigma' = -1.0: expected a number >= 0"),
    ("noise = 1.0", "key 'navigation.noise' = 1.0: expected no such key"),
])
def test_bad_navigation_is_named(tmp_path, body, words) -> None:
    f = _write(tmp_path, SURVEY.format(duration=30.0, extra="") + f"[navigation]\n{body}\n")
    with pytest.raises(ScenarioError) as e:
        scenarios.load(f)
    assert words in str(e.value) and f in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("extra, words", [
    ("jerk = 0.0", "key 'trajectory.jerk' = 0.0: expected a number > 0"),
    ("leash = -1.0", "key 'trajectory.leash' = -1.0: expected a number >= 0"),
    ("radius = 3.0", "key 'trajectory.radius' = 3.0: expected no such key for type 'waypoints'"),
])
def test_bad_path_keys_are_named(tmp_path, extra, words) -> None:
    with pytest.raises(ScenarioError, match=words.replace("(", r"\(").replace("[", r"\[")):
        scenarios.load(_write(tmp_path, SURVEY.format(duration=30.0, extra=extra)))


# ------------------------------------------------------------------------ HIL


@pytest.fixture(scope="module")
def fw() -> str:
    from hil_sim.firmware import find_posix_firmware

    return str(find_posix_firmware())


def _parity(scn, fw):
    from hil_sim import HilConfig, run
    from hil_sim.cli import parity

    r = run(scn, HilConfig(firmware=fw, duration=scn.duration))
    assert r.error is None, r.error
    ref = run(scn, HilConfig(target="sil", duration=scn.duration))
    return r, ref, parity(r, ref, ref.metrics["position_error"]["mean"])


def test_hil_waypoints_with_navigation_noise_fly_the_hosts_reference(tmp_path, fw) -> None:
    text = SURVEY.format(duration=40.0, extra="") + NAV
    scn = scenarios.load(_write(tmp_path, text))
    r, ref, p = _parity(scn, fw)
    assert r.config["parameters"]["TRAJ_SOURCE"] == 1.0 and r.config["parameters"]["MIS_LEASH"] == 5.0
    assert r.link["firmware_link_stats"]["mission_rejected"] == 0
    # the same commands at every control step: the same reference from the same noisy navigation
    assert p["samples"] == 80 and p["cmd_max_abs_diff_counts"] == 0, p
    assert np.array_equal(r.log["cmd_samples"], ref.log["cmd_samples"])
    # the reference moved (the logged one is the host's copy of the firmware's)
    assert r.log["eta_d"][-1][0] > 5.0
    e = np.linalg.norm(r.log["eta"][:, :3] - r.log["eta_d"][:, :3], axis=1)
    assert e.max() < 1.0


def test_hil_station_from_off_the_point(tmp_path, fw) -> None:
    text = ('duration = 30.0\n[initial]\neta = [0.0, 0.0, 1.0, 0.0, 0.5]\n[trajectory]\ntype = "station"\n'
            'position = [3.0, -2.0, 2.0]\npsi = -1.0\n')
    scn = scenarios.load(_write(tmp_path, text))
    r, ref, p = _parity(scn, fw)
    assert np.array_equal(r.log["cmd_samples"], ref.log["cmd_samples"]), p
    # it ends on the point with the station's heading
    sp = dataclasses.replace(scn, duration=200.0)
    long = sil.run(sp, "dlmpc")
    assert np.linalg.norm(long.log["eta"][-1][:3] - [3.0, -2.0, 2.0]) < 0.05
    assert abs(math.remainder(long.log["eta"][-1][4] + 1.0, 2 * math.pi)) < 0.02


@pytest.mark.skipif(__import__("shutil").which("qemu-system-arm") is None, reason="qemu-system-arm is not installed")
def test_pil_flies_a_waypoint_mission(tmp_path) -> None:
    """PIL: the Cortex-M4F image under QEMU takes the mission and flies the host's reference (newlib's
    float libm is not glibc's, so within a few counts rather than bit for bit)."""
    import subprocess

    from hil_sim import HilConfig, run
    from hil_sim.cli import parity

    root = FsPath(__file__).resolve().parents[2]
    subprocess.run(["make", "-s", "firmware"], cwd=root, check=True, capture_output=True, timeout=600)
    scn = scenarios.load(_write(tmp_path, SURVEY.format(duration=25.0, extra="")))
    r = run(scn, HilConfig(target="qemu", firmware=str(root / "build/mps2-an386/auvmpc-fw.elf"), odometry_every=10))
    assert r.error is None, r.error
    ref = run(scn, HilConfig(target="sil"))
    p = parity(r, ref, ref.metrics["position_error"]["mean"])
    assert p["samples"] == 50 and p["cmd_max_abs_diff_counts"] <= 5, p
    assert p["mean_error_rel_diff"] < 0.02, p
    assert r.log["eta"][-1][0] > 5.0  # it went along the first leg
