"""The campaign summary's failure rates: 95 % Wilson score intervals."""

from __future__ import annotations

import math

import pytest
from auvmpc.campaign_report import Z95, rate_rows, wilson_interval


def test_wilson_interval_known_values():
    # 5 of 100: the textbook 2.15 % .. 11.18 %
    lo, hi = wilson_interval(5, 100)
    assert lo == pytest.approx(0.02154, abs=1e-5) and hi == pytest.approx(0.11175, abs=1e-5)
    # no failure in n runs: [0, z^2 / (n + z^2)]
    for n in (10, 100, 381, 1000):
        lo, hi = wilson_interval(0, n)
        assert lo == 0.0 and hi == pytest.approx(Z95**2 / (n + Z95**2), rel=1e-12)
    # 381 runs without a failure are the fewest whose success rate's lower bound passes 99 %
    assert 1 - wilson_interval(0, 381)[1] > 0.99 > 1 - wilson_interval(0, 380)[1]
    # symmetric in k <-> n - k, inside [0, 1], nan without runs
    lo, hi = wilson_interval(30, 40)
    lo2, hi2 = wilson_interval(10, 40)
    assert lo == pytest.approx(1 - hi2) and hi == pytest.approx(1 - lo2) and 0 < lo < 0.75 < hi < 1
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_rate_rows_per_controller():
    rows = [{"controller": "a", "failed": i < 2} for i in range(50)] + [{"controller": "b", "failed": False}] * 20
    r = {x["controller"]: x for x in rate_rows(rows)}
    assert r["a"]["count"] == 50 and r["a"]["failures"] == 2 and r["a"]["rate"] == 0.04
    assert (r["a"]["ci_low"], r["a"]["ci_high"]) == wilson_interval(2, 50)
    assert r["b"]["failures"] == 0 and r["b"]["success_low"] == pytest.approx(1 - wilson_interval(0, 20)[1])


def test_a_reproducer_keeps_the_fault_tables():
    """A failed run's scenario file (campaign_report.to_toml) carries its [[fault]] list."""
    import tomllib

    from auvmpc import scenarios
    from auvmpc.campaign_report import to_toml

    d = {"duration": 30.0, "vehicle": "bluerov2-heavy", "trajectory": {"type": "spiral"},
         "fault": [{"thruster": 3, "at": 12.5, "kind": "stuck", "value": -0.25}]}
    back = tomllib.loads(to_toml(d))
    assert back == d
    assert scenarios.from_dict(back).faults[0].value == -0.25
