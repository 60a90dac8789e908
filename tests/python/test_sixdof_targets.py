"""The BlueROV2 Heavy on its 6-DOF plant with the allocation's roll row (every controller gets it):
the designed MPC beats TSMC on the spiral, the survey and station keeping (mean error after 20 s,
currents to 0.3 m/s), each within about twice its measured error (docs/vehicles.md)."""

from __future__ import annotations

import pytest
from auvmpc import scenarios, sil

# measured (m, mean after 20 s): dlmpc / mpc / tsmc
MEASURED = {
    "bluerov2-spiral": (0.0001, 0.0262, 0.0450),
    "bluerov2-survey": (0.0001, 0.0084, 0.0151),
    "bluerov2-station": (0.0001, 0.0158, 0.0279),
}


@pytest.mark.parametrize("name", sorted(MEASURED))
def test_dlmpc_beats_tsmc_on_the_six_dof_plant(name):
    scn = scenarios.load(name)
    assert scn.plant_dof is None  # the preset's plant: 6-DOF
    got = {c: sil.run(scn, c).metrics["position_error"]["mean"] for c in ("dlmpc", "tsmc")}
    d, _, t = MEASURED[name]
    assert got["dlmpc"] < got["tsmc"], got
    assert got["dlmpc"] <= 2 * max(d, 0.001), got
    assert got["tsmc"] <= 2 * t, got
