"""The operating envelope (docs/mpc.md, "Envelope"): seeded random scenarios far beyond the
paper's three, flown by the double-loop MPC with the host's default preset.

54 cases of auvmpc.envelope (seed 2026): spiral, lawnmower waypoints and station keeping;
starts 5-50 m off with any heading; currents up to 0.4 m/s, told and not, half with a
Gauss-Markov part; plant mass, inertias and damping off by up to +-20 %; 25 of them with
navigation noise (a [navigation] table: position 2-6 cm, depth 1-2 cm, attitude 0.1-0.5 deg,
velocity 0.5-1.5 cm/s, 5 or 10 Hz, 0-0.1 s late). 120 s each (a station: until the way
there has ended, plus the settle window), the settled error is the mean over the last 30 s.
Every run must

* settle: mean error below BOUND[kind][noisy] (measured worst, noise-free / noisy: spiral
  0.009 / 0.097 m, station 0.010 / 0.093 m, waypoints 0.012 / 0.083 m; a waypoint run is
  still on its path in the window, and its error is tracking error: 0.43 / 0.42 m before
  the outer reference-velocity feedforward, when the outer loop ran ahead of the
  reference's deceleration ramps, docs/mpc.md);
* never run away (a spiral: never more than 5 m further from the reference than it
  started; a path starts at the vehicle: never more than 5 m from it);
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
#: Settled-error bounds (m) per kind, (noise-free, with navigation noise): about twice the
#: worst measured (see above); navigation noise alone gives several cm on a spiral or station.
BOUND = {"spiral": (0.05, 0.2), "station": (0.05, 0.2), "waypoints": (0.05, 0.2)}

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
        offsets.append(float(np.linalg.norm(scn.eta0[:3] - ev.first_point(c))))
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
    # navigation noise: a share of the cases, on every kind, within the sampler's ranges
    noisy = [c for c in CASES if "navigation" in c]
    assert 0.3 * N_CASES <= len(noisy) <= 0.6 * N_CASES
    assert {c["trajectory"]["type"] for c in noisy} == set(ev.TRAJECTORIES)
    for c in noisy:
        nav = c["navigation"]
        r = ev.NAV_RANGES
        assert all(r["position_sigma"][0] <= x <= r["position_sigma"][1] for x in nav["position_sigma"])
        assert r["depth_sigma"][0] <= nav["depth_sigma"] <= r["depth_sigma"][1]
        assert all(lo <= x <= hi for x, (lo, hi) in zip(nav["attitude_sigma"], r["attitude_sigma"]))
        assert all(r["velocity_sigma"][0] <= x <= r["velocity_sigma"][1] for x in nav["velocity_sigma"])
        assert nav["rate_hz"] in ev.NAV_RATES_HZ and 0.0 <= nav["latency"] <= ev.NAV_LATENCY_MAX + 1e-9
    # a station runs until its path has ended, plus the settle window
    for c in CASES:
        if c["trajectory"]["type"] == "station":
            assert c["metric_start"] >= ev.path_duration(c) - 1e-9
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
            and o.settled_mean <= BOUND[o.trajectory][o.noisy]
            and o.failed_run_max <= cap
            and o.fallback == 0
            and o.violations == 0
        )
        if not ok:
            bad.append(f"{o.name} ({o.trajectory}{', noisy' if o.noisy else ''}, {o.offset:.1f} m off): settled {o.settled_mean:.3f} m, "
                       f"max {o.max_error:.1f} m, longest failed run {o.failed_run_max}, fallback {o.fallback}, "
                       f"violations {o.violations}")
    assert not bad, "\n".join(bad)
    # the start distance is really closed: on the feasible references (spiral, station) the
    # worst settled error is a small fraction of it
    assert max(o.settled_mean / o.offset for o in outcomes if o.trajectory != "waypoints") < 0.03


def test_navigation_noise_reaches_the_controller(outcomes):
    """The noisy cases fly on what the navigation source gives (through the state estimator,
    docs/estimator.md): on every kind their settled error is above the noise-free cases' (and, by
    the bound above, still small). Measured: 2.0x on waypoints, the least (3x was asked before the estimator)."""
    for kind in ev.TRAJECTORIES:
        clean = [o.settled_mean for o in outcomes if o.trajectory == kind and not o.noisy]
        noisy = [o.settled_mean for o in outcomes if o.trajectory == kind and o.noisy]
        assert clean and noisy
        assert np.median(noisy) > 1.5 * np.median(clean), (kind, np.median(noisy), np.median(clean))


def test_estimate_everywhere_flies_the_estimator_in_a_noise_free_case_too():
    """envelope_bench --estimate: run_case(estimate=True) puts the estimator in the loop of a
    noise-free case as well (its exact state fused at every plant step): another run, that
    still settles without a held QP or a violation."""
    case = next(c for c in CASES if "navigation" not in c and c["trajectory"]["type"] == "spiral")
    plain, est = ev.run_case(case), ev.run_case(case, estimate=True)
    assert not est.noisy and est.settled_mean != plain.settled_mean
    assert not est.runaway and est.held == 0 and est.violations == 0
    assert est.settled_mean <= BOUND["spiral"][0]
