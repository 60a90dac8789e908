"""In-process SIL: each controller tracks the spiral, runs are reproducible."""

import dataclasses
import json

import numpy as np
import pytest
from auvmpc import scenarios, sil

pytest.importorskip("auvmpc.native")


@pytest.fixture(scope="module")
def none_runs():
    s = scenarios.load("paper-none")
    return {c: sil.run(s, c, duration=60.0) for c in ("dlmpc", "mpc", "tsmc")}


@pytest.mark.parametrize("controller, bound", [("dlmpc", 0.01), ("mpc", 0.01), ("tsmc", 0.01)])
def test_each_controller_tracks_the_spiral(none_runs, controller, bound):
    r = none_runs[controller]
    pe = r.metrics["position_error"]
    assert pe["mean"] < bound and pe["max"] < 5 * bound
    assert r.metrics["hard_constraint_violations"]["total"] == 0
    # it starts 5 m off the path and closes the gap
    err0 = np.linalg.norm(r.log["eta"][0, :3] - r.log["eta_d"][0, :3])
    assert err0 == pytest.approx(5.0)


def test_dlmpc_reports_its_qps(none_runs):
    qp = none_runs["dlmpc"].metrics["qp"]
    assert set(qp) == {"outer", "inner"}
    assert sum(qp["outer"]["status"].values()) == 120
    assert qp["outer"]["status"].get("optimal", 0) == 120 and qp["inner"]["held"] == 0
    assert "inner" not in none_runs["mpc"].metrics["qp"]


def test_paper_mode_is_coarser_than_ltv():
    s = scenarios.load("paper-none")
    paper = sil.run(s, "dlmpc", duration=60.0, mode="paper").metrics["position_error"]["mean"]
    ltv = sil.run(s, "dlmpc", duration=60.0, mode="ltv").metrics["position_error"]["mean"]
    assert ltv < paper / 3


def test_same_seed_same_json_bit_for_bit():
    s = scenarios.load("paper-random")
    a = json.dumps(sil.run(s, "dlmpc", seed=7, duration=30.0).to_json(), sort_keys=True)
    b = json.dumps(
        sil.run(scenarios.load("paper-random"), "dlmpc", seed=7, duration=30.0).to_json(), sort_keys=True
    )
    c = json.dumps(sil.run(s, "dlmpc", seed=8, duration=30.0).to_json(), sort_keys=True)
    assert a == b
    assert a != c


def _no_estimate(s):
    """The scenario with the current estimate off: an untold current is taken as zero."""
    over = {**s.controller_settings, "dlmpc": {**s.controller_settings["dlmpc"], "current_estimate_gain": 0.0}}
    return dataclasses.replace(s, controller_settings=over)


def test_telling_the_current_helps_the_designed_mpc():
    s = scenarios.load("paper-current")
    told = sil.run(s, "dlmpc", duration=60.0, told=True)
    blind = sil.run(_no_estimate(s), "dlmpc", duration=60.0, told=False)
    assert told.config["current_told"] and not blind.config["current_told"]
    assert told.metrics["position_error"]["mean"] < 0.5 * blind.metrics["position_error"]["mean"]
    np.testing.assert_array_equal(told.log["current_used_samples"][-1], [0.15, 0.15, 0.0])
    assert np.all(blind.log["current_used_samples"] == 0.0)
    # the baselines have no current input
    assert sil.run(s, "tsmc", duration=25.0, told=True).config["current_told"] is False


def test_an_untold_current_is_estimated_and_its_offset_removed():
    """The ltv preset estimates an untold current (offset-free): the estimate converges
    to the scenario's current and the error after 20 s comes within 20 % of the told run's."""
    s = scenarios.load("paper-current")
    est = sil.run(s, "dlmpc", duration=100.0, told=False)
    c = est.log["current_used_samples"]
    np.testing.assert_allclose(c[-1], [0.15, 0.15, 0.0], atol=0.003)
    assert np.abs(c[10] - [0.15, 0.15, 0.0]).max() > 0.05  # it is learned, not given
    told = sil.run(s, "dlmpc", duration=100.0, told=True)
    assert est.metrics["position_error"]["mean"] < 1.2 * told.metrics["position_error"]["mean"] + 5e-4
    blind = sil.run(_no_estimate(s), "dlmpc", duration=100.0, told=False)
    assert blind.metrics["position_error"]["mean"] > 5 * est.metrics["position_error"]["mean"]


def test_float_build_tracks_like_double():
    s = scenarios.load("paper-none")
    f = sil.run(s, "dlmpc", duration=40.0, precision="float").metrics["position_error"]["mean"]
    d = sil.run(s, "dlmpc", duration=40.0, precision="double").metrics["position_error"]["mean"]
    assert f == pytest.approx(d, rel=0.2, abs=1e-3)


def test_model_mismatch_is_a_plant_override(tmp_path):
    p = tmp_path / "heavy.toml"
    p.write_text(
        'duration = 40.0\n[trajectory]\ntype = "spiral"\n[plant.vehicle]\nm = 240.0\n'
        "d_lin = [90.0, 120.0, 120.0, 60.0, 60.0]\n"
    )
    s = scenarios.load(str(p))
    assert s.plant.m == 240.0
    r = sil.run(s, "dlmpc")
    assert r.metrics["position_error"]["mean"] < 0.1  # the loops absorb a 30 % mass error
    assert r.metrics["hard_constraint_violations"]["total"] == 0


def test_plots_are_written(none_runs, tmp_path):
    from auvmpc.plots import plot_runs

    paths = plot_runs(list(none_runs.values()), tmp_path, prefix="t")
    # the paper's four (trajectory, tracking, error, inputs), then attitude/velocity and the current
    assert [p.name.removeprefix("t-") for p in paths] == [
        "trajectory3d.png", "tracking.png", "error.png", "inputs.png", "attitude-velocity.png", "current.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10000


@pytest.mark.parametrize("name", ["paper-current", "paper-random"])
def test_designed_mpc_beats_both_baselines_under_disturbance(name):
    # the target, on the first 60 s (the full 200 s runs belong to make sil)
    s = scenarios.load(name)
    mean = {
        c: sil.run(s, c, duration=60.0).metrics["position_error"]["mean"] for c in ("dlmpc", "mpc", "tsmc")
    }
    assert mean["dlmpc"] < 0.8 * min(mean["mpc"], mean["tsmc"]), mean
