"""Scenario files, trajectories and disturbances."""

import math
import re

import numpy as np
import pytest
from auvmpc import scenarios
from auvmpc.disturbances import DisturbanceSpec, GaussMarkov
from auvmpc.scenarios import ScenarioError
from auvmpc.trajectories import Path, Spiral, wrap_pi

GOOD = """
duration = 30.0
[trajectory]
type = "spiral"
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def test_builtin_scenarios_load():
    assert {"paper-none", "paper-current", "paper-random"} <= set(scenarios.builtin_names())
    cur = scenarios.load("paper-current")
    assert cur.disturbance.current_ned == (0.15, 0.15, 0.0)
    assert cur.duration == 200.0 and cur.metric_start == 20.0
    assert np.array_equal(cur.eta0, [0, 5, 0, 0, 0])
    rnd = scenarios.load("paper-random")
    assert rnd.disturbance.random_sigma == 0.2 and rnd.disturbance.random_hold == 0.5


def test_minimal_file_gets_defaults(tmp_path):
    s = scenarios.load(_write(tmp_path, GOOD))
    assert s.dt == 0.05 and s.metric_start == 20.0 and s.disturbance.told
    assert isinstance(s.trajectory, Spiral)


@pytest.mark.parametrize(
    "text, key, expected",
    [
        ("duration = 'fast'\n[trajectory]\ntype='spiral'\n", "duration", "finite number"),
        ("duration = nan\n[trajectory]\ntype='spiral'\n", "duration", "finite number"),
        ("duration = -5.0\n[trajectory]\ntype='spiral'\n", "duration", "> 0"),
        ("[trajectory]\ntype='spiral'\n", "duration", "missing"),
        (GOOD + "[disturbance]\ncurrent_ned = [0.1, 0.2]\n", "disturbance.current_ned", "3 finite numbers"),
        (
            GOOD + "[disturbance]\ncurrent_ned = [0.1, inf, 0]\n",
            "disturbance.current_ned",
            "3 finite numbers",
        ),
        (GOOD + "[disturbance]\ntold = 'yes'\n", "disturbance.told", "true or false"),
        (GOOD + "[disturbance]\ncurent_ned = [0, 0, 0]\n", "disturbance.curent_ned", "no such key"),
        (GOOD + "[plant]\ndt = 0.1\n", "plant.dt", "at most 0.05"),
        (GOOD + "[plant.vehicle]\nm = 0\n", "plant.vehicle.m", "> 0"),
        (GOOD + "[initial]\neta = [0, 0, 0, 2.0, 0]\n", "initial.eta", "pitch"),
        ("duration = 30.0\n[trajectory]\ntype='circle'\n", "trajectory.type", "one of"),
        ("duration = 30.0\n[trajectory]\ntype='spiral'\nspeed=1.0\n", "trajectory.speed", "no such key"),
        (
            "duration = 30.0\n[trajectory]\ntype='waypoints'\npoints=[[0,0,0],[1,0,0]]\n",
            "trajectory.speed",
            "missing",
        ),
        (
            "duration = 30.0\n[trajectory]\ntype='waypoints'\nspeed=1.0\npoints=[[0,0,0]]\n",
            "trajectory.points",
            "at least two",
        ),
        ("metric_start = 40.0\n" + GOOD, "metric_start", "less than duration"),
        (GOOD + "[controller.dlmpc]\nts = nan\n", "controller.dlmpc.ts", "finite"),
    ],
)
def test_bad_files_name_file_key_and_expectation(tmp_path, text, key, expected):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as exc:
        scenarios.load(path)
    msg = str(exc.value)
    assert path in msg and f"'{key}'" in msg and expected in msg


@pytest.mark.parametrize(
    "text, shown",
    [
        ("duration = 'fast'\n[trajectory]\ntype='spiral'\n", "key 'duration' = 'fast': expected"),
        (GOOD + "[disturbance]\ncurrent_ned = [0.1, 0.2]\n", "= [0.1, 0.2]: expected a list of 3"),
        (GOOD + "[plant]\ndt = 0.1\n", "key 'plant.dt' = 0.1: expected at most 0.05"),
        (GOOD + "[disturbance]\nrandom_sigma = -0.2\n", "= -0.2: expected a number >= 0"),
        (GOOD + "[controller.pid]\nk = 1\n", "'controller.pid' = {'k': 1}: expected no such key"),
    ],
)
def test_bad_values_are_shown_beside_the_expectation(tmp_path, text, shown):
    with pytest.raises(ScenarioError, match=re.escape(shown)):
        scenarios.load(_write(tmp_path, text))


def test_not_toml_and_unknown_name(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        scenarios.load(_write(tmp_path, "duration = = 3"))
    with pytest.raises(ScenarioError, match="unknown scenario 'paper-nope'.*paper-current"):
        scenarios.load("paper-nope")
    with pytest.raises(ScenarioError, match="no such scenario file"):
        scenarios.load(str(tmp_path / "missing.toml"))


def test_controller_settings_errors_name_the_key(tmp_path):
    pytest.importorskip("auvmpc.native")
    from auvmpc import sil

    s = scenarios.load(_write(tmp_path, GOOD + "[controller.dlmpc.outer]\nqq = [1, 1, 1, 1, 1]\n"))
    with pytest.raises(ScenarioError, match=r"\[controller.dlmpc\].*outer.qq"):
        sil.build_controller(s, "dlmpc")
    from auvmpc.controllers import horizon_limits

    np_max, nc_max = horizon_limits()
    s = scenarios.load(_write(tmp_path, GOOD + f"[controller.dlmpc.outer]\nnp = {np_max}\n"))
    sil.build_controller(s, "dlmpc")  # the largest horizon is accepted by the C library
    from auvmpc.native import AuvmpcError, Controller

    for over in ({"np": np_max + 1, "nc": 1}, {"np": np_max, "nc": nc_max + 1}):  # and one more is not
        with pytest.raises(AuvmpcError, match="AUVMPC_ERR_DIMENSION"):
            Controller(settings={"outer": over})
    s = scenarios.load(_write(tmp_path, GOOD + f"[controller.dlmpc.outer]\nnp = {np_max + 1}\n"))
    msg = rf"s.toml: \[controller.dlmpc\] outer.np = {np_max + 1}: expected an integer in 1\.\.{np_max} "
    with pytest.raises(ScenarioError, match=msg + r"\(AUVMPC_NP_MAX.*AUVMPC_ERR_DIMENSION"):
        sil.build_controller(s, "dlmpc")
    s = scenarios.load(_write(tmp_path, GOOD + f"[controller.mpc.inner]\nnc = {nc_max + 1}\n"))
    with pytest.raises(
        ScenarioError, match=rf"\[controller.mpc\] inner.nc = {nc_max + 1}: expected an integer in 1"
    ):
        sil.build_controller(s, "mpc")
    s = scenarios.load(_write(tmp_path, GOOD + "[controller.dlmpc.outer]\nnp = 3\nnc = 4\n"))
    with pytest.raises(ScenarioError, match=r"outer.nc = 4: expected an integer in 1\.\.3 \(at most np = 3"):
        sil.build_controller(s, "dlmpc")
    s = scenarios.load(_write(tmp_path, GOOD + "[controller.tsmc]\np_over_q = 3.0\n"))
    with pytest.raises(ScenarioError, match=r"tsmc.p_over_q.*\(1, 2\)"):
        sil.build_controller(s, "tsmc")


def test_spiral_reference_follows_the_tangent():
    sp = Spiral()
    for t in (0.0, 10.0, 50.0, 123.0):
        eta, eta_dot, eta_ddot = sp.eta_rates(t)
        assert eta[0] == pytest.approx(10 * math.sin(0.03 * t))
        assert eta[1] == pytest.approx(10 * math.cos(0.03 * t))
        assert eta[2] == pytest.approx(-0.05 * t)
        assert eta[4] == pytest.approx(wrap_pi(-0.03 * t))  # clockwise seen from above
        assert eta[3] == pytest.approx(math.atan2(0.05, 0.3))  # rising (z up), nose up
        assert eta_dot[4] == pytest.approx(-0.03) and eta_dot[3] == pytest.approx(0.0, abs=1e-12)
        assert np.allclose(eta_ddot[3:], 0.0, atol=1e-8)


def test_horizon_unwraps_yaw_near_the_measurement():
    sp = Spiral()
    t = (math.pi - 0.05) / 0.03  # psi_d crosses -pi inside the horizon
    rows = sp.horizon(t, 0.5, 40, psi_now=math.pi - 0.0)
    assert np.all(np.abs(np.diff(rows[:, 4])) < 0.1)
    assert abs(rows[0, 4] - math.pi) < 0.2


def test_waypoints_fly_at_cruise_speed_with_smooth_corners():
    wp = Path(points=[[20, 0, 0], [20, 20, 5]], speed=0.5, blend=3.0)
    wp.start(np.zeros(5))
    ts = np.arange(0.0, wp.duration + 10, 0.25)
    rows = [wp.eval(t) for t in ts]
    pos = np.array([r[0][:3] for r in rows])
    speeds = np.linalg.norm(np.diff(pos, axis=0), axis=1) / 0.25
    assert speeds.max() < 0.5 * (1 + 1e-6) and np.any(speeds > 0.499)  # cruises on the first leg
    psi = np.array([r[0][4] for r in rows])
    assert np.max(np.abs(np.diff(psi))) < 0.04 * 0.25 * 1.001  # no jump at the corner: within the yaw rate
    assert psi[0] == pytest.approx(0.0) and psi[-1] == pytest.approx(math.pi / 2, abs=1e-6)
    assert np.allclose(wp.eval(1e4)[0][:3], [20, 20, 5])
    assert np.allclose(wp.eval(1e4)[1], 0.0)


def test_station_hold():
    st = Path(points=[[1.0, 2.0, 3.0]], final_psi=0.5, name="station")
    st.start(np.array([1.0, 2.0, 3.0, 0.0, 0.0]))  # on the station: turns to psi 0.5 in place, then holds
    st.update(0.0, np.array([1.0, 2.0, 3.0, 0.0, 0.0]), 0.5, 4)
    st._tau = (1e3, 1e3)
    eta, eta_dot, _ = st.eta_rates(40.0)
    assert np.allclose(eta, [1, 2, 3, 0, 0.5]) and np.allclose(eta_dot, 0.0)


def test_random_disturbance_held_per_sample_and_seeded():
    spec = DisturbanceSpec(random_sigma=0.2, random_hold=0.5)
    a = spec.realize(4001, 0.05, seed=3).values
    b = spec.realize(4001, 0.05, seed=3).values
    c = spec.realize(4001, 0.05, seed=4).values
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    blocks = a[:4000, :2].reshape(400, 10, 2)
    assert np.all(blocks == blocks[:, :1, :])  # held over each 0.5 s
    assert np.all(a[:, 2] == 0.0)
    assert np.std(blocks[:, 0, :]) == pytest.approx(0.2, rel=0.1)


def test_gauss_markov_statistics():
    spec = DisturbanceSpec(
        current_ned=(0.1, 0.0, 0.0),
        gauss_markov=GaussMarkov(mean=(0.0, 0.05, 0.0), time_constant=5.0, sigma=0.1),
    )
    v = spec.realize(200000, 0.05, seed=1).values
    assert np.mean(v[:, 0]) == pytest.approx(0.1, abs=0.01)
    assert np.mean(v[:, 1]) == pytest.approx(0.05, abs=0.01)
    assert np.std(v[:, 2]) == pytest.approx(0.1, rel=0.1)
    lag = int(5.0 / 0.05)
    x = v[:, 2] - v[:, 2].mean()
    rho = np.dot(x[:-lag], x[lag:]) / np.dot(x, x)
    assert rho == pytest.approx(math.exp(-1), abs=0.1)  # correlation time = time constant


def _lag_correlation(v, lag):
    x = v - v.mean(axis=0)
    return float((x[:-lag] * x[lag:]).sum() / (x * x).sum())


@pytest.mark.parametrize(
    "spec",
    [
        DisturbanceSpec(random_sigma=0.2, random_hold=0.5),
        DisturbanceSpec(random_sigma=0.2, random_hold=1.5),
        DisturbanceSpec(gauss_markov=GaussMarkov(time_constant=3.0, sigma=0.1)),
        DisturbanceSpec(random_sigma=0.1, random_hold=0.5, gauss_markov=GaussMarkov(time_constant=4.0, sigma=0.1)),
    ],
)
def test_persistence_is_the_correlation_one_sample_apart(spec):
    """What the controller's forecast assumes is what the drawn current does, sample to sample."""
    ts, dt = 0.5, 0.05
    v = spec.realize(400000, dt, seed=2).values[:: round(ts / dt)]  # the current at the sample instants
    axes = [0, 1, 2] if spec.gauss_markov is not None else [0, 1]
    assert _lag_correlation(v[:, axes], 1) == pytest.approx(spec.persistence(ts), abs=0.02)


def test_persistence_edge_cases():
    assert DisturbanceSpec(current_ned=(0.15, 0.15, 0.0)).persistence(0.5) == 1.0  # nothing varies
    assert DisturbanceSpec(random_sigma=0.2, random_hold=0.5).persistence(0.5) == 0.0
    assert DisturbanceSpec(random_sigma=0.2, random_hold=0.5).persistence(1.0) == 0.0
    gm = DisturbanceSpec(gauss_markov=GaussMarkov(time_constant=60.0, sigma=0.05))
    assert gm.persistence(0.5) == pytest.approx(math.exp(-0.5 / 60.0), rel=1e-12)
    with pytest.raises(ValueError, match="ts must be > 0"):
        gm.persistence(0.0)


def test_auto_persistence_comes_from_the_scenario(tmp_path):
    pytest.importorskip("auvmpc.native")
    from auvmpc import sil

    assert sil.controller_config(scenarios.load("paper-random"), "dlmpc", None)["current_persistence"] == 0.0
    assert sil.controller_config(scenarios.load("paper-current"), "dlmpc", None)["current_persistence"] == 1.0
    gm = scenarios.load(_write(tmp_path, GOOD + "[disturbance.gauss_markov]\ntime_constant = 10.0\nsigma = 0.1\n"))
    assert sil.controller_config(gm, "dlmpc", None)["current_persistence"] == pytest.approx(math.exp(-0.05))
    # a scenario's own number wins, and the C controller gets it
    own = scenarios.load(_write(tmp_path, GOOD + "[controller.dlmpc]\ncurrent_persistence = 0.25\n"))
    ctl, cfg = sil.build_controller(own, "dlmpc")
    assert cfg["current_persistence"] == 0.25 and ctl.ctl.settings["current_persistence"] == 0.25
    # the paper preset holds the current, as the paper does
    assert "current_persistence" not in sil.controller_config(scenarios.load("paper-random"), "dlmpc", "paper")


@pytest.mark.parametrize(
    "text,match",
    [
        ("current_persistence = 1.5", r"current_persistence = 1\.5: expected a number in \[0, 1\]"),
        ("current_persistence = -0.1", r"current_persistence = -0\.1: expected a number in \[0, 1\]"),
        ("current_persistence = 'often'", r"current_persistence: expected a number, got 'often'"),
        ("current_mean_window = 0", r"current_mean_window = 0: expected an integer in 1\.\.100000"),
        ("current_mean_window = 100001", r"current_mean_window = 100001: expected an integer in 1\.\.100000"),
    ],
)
def test_current_forecast_errors_name_the_key(tmp_path, text, match):
    pytest.importorskip("auvmpc.native")
    from auvmpc import sil

    s = scenarios.load(_write(tmp_path, GOOD + f"[controller.dlmpc]\n{text}\n"))
    with pytest.raises(ScenarioError, match=r"s\.toml: \[controller\.dlmpc\] " + match):
        sil.build_controller(s, "dlmpc")


def test_current_window_maximum_agrees_with_the_library():
    pytest.importorskip("auvmpc.native")
    from auvmpc.controllers import CURRENT_WINDOW_MAX
    from auvmpc.native import load

    ffi, lib = load("double")
    s = ffi.new("auvmpc_settings_t *")
    lib.auvmpc_settings_default(s)
    s.current_mean_window = CURRENT_WINDOW_MAX
    assert lib.auvmpc_settings_check(s) == 0
    s.current_mean_window = CURRENT_WINDOW_MAX + 1
    assert lib.auvmpc_settings_check(s) == lib.AUVMPC_ERR_SETTING
