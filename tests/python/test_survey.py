"""The lawnmower survey (bench/envelope_bench.py, docs/mpc.md "Envelope"), flown
briefly in SIL: three legs of 40 m, 10 m apart, at 0.5 m/s, starting on the path, no current,
no noise. The reference slows for each corner (jerk-limited ramps, yaw rate 0.04 rad/s).

With the preset's outer reference-velocity feedforward (``outer_feedforward``, firmware
``MPC_O_FF``) a held outer move follows the reference's velocity profile: worst error after
20 s below BOUND (measured worst / mean: double-loop MPC 0.0195 / 0.0019 m, conventional MPC,
the same outer loop, 0.0249 / 0.0023 m). Without it the last of the Nc = 4 moves is held for
36 steps as a constant velocity, so a deceleration ramp entering the horizon makes the
optimum run ahead of the reference (measured 0.92 / 0.20 m and 0.89 / 0.19 m): the same
bound fails, which the test checks too, so that the bound measures the feedforward. 310 s
of simulated time per run, about 1 s each.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from auvmpc import envelope as ev
from auvmpc import scenarios, sil, tuning

#: Worst position error after 20 s, m (the aim is 0.2 m; measured 0.0195 / 0.0249 m).
BOUND = 0.05
LEGS, LEG, SPACING, SPEED = 3, 40.0, 10.0, 0.5


def survey_scenario():
    pts = ev.lawnmower([0.0, 0.0], 0.0, LEG, SPACING, LEGS, 5.0)
    length = sum(float(np.linalg.norm(np.subtract(b, a))) for a, b in itertools.pairwise(pts))
    return scenarios.from_dict({
        "name": "survey-short",
        "duration": float(round(length / SPEED + 30.0)),
        "metric_start": 20.0,
        "initial": {"eta": [0.0, 0.0, 5.0, 0.0, 0.0]},
        "trajectory": {"type": "waypoints", "points": pts, "speed": SPEED, "blend": 2.0},
    })


def test_the_preset_has_the_feedforward():
    assert tuning.PRESETS["ltv"]["outer_feedforward"] is True
    assert tuning.PRESETS["paper"]["outer_feedforward"] is False


@pytest.mark.parametrize("controller", ["dlmpc", "mpc"])
def test_survey_tracks_the_deceleration_ramps(controller, monkeypatch):
    scn = survey_scenario()
    r = sil.run(scn, controller)
    pe = r.metrics["position_error"]
    assert r.config["settings"]["outer_feedforward"] is True
    assert all(v["held"] == 0 for v in r.metrics.get("qp", {}).values())
    assert pe["max"] < BOUND, pe
    # the old preset (no feedforward) on the same survey: far outside the bound
    monkeypatch.setitem(tuning.PRESETS, "ltv", tuning.merge(tuning.PRESETS["ltv"], {"outer_feedforward": False}))
    old = sil.run(scn, controller).metrics["position_error"]
    assert old["max"] > 4 * BOUND, old
    assert old["mean"] > 5 * pe["mean"], (old, pe)
