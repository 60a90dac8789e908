"""The operating envelope (docs/mpc.md, "Envelope"): seeded random scenarios far beyond the
paper's three, flown by the double-loop MPC with the host's default preset.

54 cases of auvmpc.envelope (seed 2026): spiral, lawnmower waypoints and station keeping;
starts 5-50 m off with any heading; currents up to 0.4 m/s, told and not, half with a
Gauss-Markov part; plant mass, inertias and damping off by up to +-20 %. 120 s each, the
settled error is the mean over the last 30 s. Every run must

* settle: mean error below 0.15 m (spiral, station) or 1.5 m (waypoints: the lawnmower's
  180 deg turns take the vehicle about 60 s at the paper's yaw-rate limit of 0.05 rad/s, so
  today's time-parameterised reference cannot be followed through them);
* never run away (never more than 5 m further from the reference than it started);
* hold no QP beyond the cap (no run of failed solves longer than hold_max, no fallback);
* give finite outputs and violate no hard constraint.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from auvmpc import envelope as ev
from auvmpc.native import Controller

SEED = 2026
N_CASES = 54
DURATION, SETTLE = 120.0, 30.0
BOUND = {"spiral": 0.15, "station": 0.15, "waypoints": 1.5}

CASES = ev.cases(N_CASES, SEED, duration=DURATION, settle=SETTLE)


def test_the_cases_cover_the_envelope():
    kinds = {c["trajectory"]["type"] for c in CASES}
    assert kinds == set(ev.TRAJECTORIES)
    told = [c["disturbance"]["told"] for c in CASES]
    assert any(told) and not all(told)
    assert sum("gauss_markov" in c["disturbance"] for c in CASES) >= 10
    default = Controller.default_vehicle()
    offsets, currents, headings = [], [], []
    for c in CASES:
        scn = ev.scenarios.from_dict(c)  # a valid scenario
        assert tomllib.loads(ev.to_toml(c)) == c  # and a TOML file's worth
        offsets.append(float(np.linalg.norm(scn.eta0[:3] - scn.trajectory.eta(0.0)[:3])))
        dist = c["disturbance"]
        sigma = dist.get("gauss_markov", {}).get("sigma", 0.0)
        currents.append(float(np.linalg.norm(dist["current_ned"])) + 3 * sigma)
        headings.append(c["initial"]["eta"][4])
        veh = c["plant"]["vehicle"]
        for key in ("m", "iy", "iz"):
            assert abs(veh[key] / default[key] - 1) <= ev.MISMATCH + 1e-12
        for key in ("d_lin", "d_quad"):
            ratio = np.asarray(veh[key]) / np.asarray(default[key])
            assert np.all(np.abs(ratio - 1) <= ev.MISMATCH + 1e-12)
    assert 5.0 <= min(offsets) and max(offsets) <= 50.0 and max(offsets) > 40.0
    assert max(currents) <= ev.CURRENT_MAX + 1e-12 and max(currents) > 0.3
    assert np.ptp(headings) > 1.5 * math.pi
    # a case depends only on (seed, index)
    assert ev.sample(SEED, 7, duration=DURATION, settle=SETTLE) == CASES[7]


@pytest.fixture(scope="module")
def outcomes():
    return [ev.run_case(c) for c in CASES]


def test_every_run_settles_without_runaway_held_qp_nan_or_violation(outcomes):
    cap = Controller.default_settings()["hold_max"]
    bad = []
    for c, o in zip(CASES, outcomes):
        ok = (
            not o.nonfinite
            and not o.runaway
            and o.settled_mean <= BOUND[o.trajectory]
            and o.failed_run_max <= cap
            and o.fallback == 0
            and o.violations == 0
        )
        if not ok:
            bad.append(f"{o.name} ({o.trajectory}, {o.offset:.1f} m off): settled {o.settled_mean:.3f} m, "
                       f"max {o.max_error:.1f} m, longest failed run {o.failed_run_max}, fallback {o.fallback}, "
                       f"violations {o.violations}")
    assert not bad, "\n".join(bad)
    # the start distance is really closed: on the feasible references (spiral, station) the
    # worst settled error is a small fraction of it
    assert max(o.settled_mean / o.offset for o in outcomes if o.trajectory != "waypoints") < 0.03
