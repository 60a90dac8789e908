"""The allocation's roll row (firmware/app/roll_alloc.c) against an independent numpy least-squares
solution: healthy and with each thruster dead, the thrusts are the minimum-norm solution of the six
rows [B; k] f = [tau; K]; a set without roll beside the five rows gives the five rows' solution (the
limit of a weighted least squares whose roll weight goes to zero); the paper's chain is unchanged."""

from __future__ import annotations

import numpy as np
import pytest
from auvmpc import vehicles
from auvmpc.thrusters import NTHR, Thrusters

BLUE = "bluerov2-heavy"


def _roll_thrusts(thr: Thrusters, tau, k: float) -> np.ndarray:
    """The roll row's thrusts (before quantization) of tau and the demand K latched from roll."""
    ffi, lib = thr.ffi, thr.lib
    r = thr._roll
    kp = float(r.kp)
    lib.auvmpc_roll_alloc_demand(r, -k / kp, 0.0)  # K = -kp phi
    assert abs(float(r.k_demand) - k) < 1e-9
    t = ffi.new("auvmpc_real_t[5]", [float(x) for x in tau])
    cmd = ffi.new("int16_t[8]")
    f = ffi.new("auvmpc_real_t[8]")
    info = ffi.new("auvmpc_alloc_info_t *")
    assert lib.auvmpc_roll_alloc_commands(r, thr._alloc, t, cmd, f, info) == 0
    assert info.scale == 1.0, "the test's tau must be inside the envelope"
    return np.array(list(f))


def _k_row(vehicle: str) -> np.ndarray:
    pre = vehicles.preset(vehicle)
    return np.array([p[1] * d[2] - p[2] * d[1] for p, d in zip(pre.positions, pre.directions)])


@pytest.mark.parametrize("failed", [None, *range(NTHR)])
def test_roll_row_is_the_six_row_least_squares_solution(failed):
    thr = Thrusters("double", 0.0, vehicle=BLUE)
    assert thr.roll_row and thr.roll_state["enabled"]
    gain = np.ones(NTHR)
    if failed is not None:
        gain[failed] = 0.0
        assert thr.set_health(gain)
    rest = [i for i in range(NTHR) if gain[i] > 0]
    k_row = _k_row(BLUE)
    np.testing.assert_allclose(thr.roll_state["k_row"], k_row, atol=1e-12)
    b6 = np.vstack([thr.B, k_row])[:, rest]
    assert np.linalg.matrix_rank(b6) == 6 and thr.roll_state["authority"]
    rng = np.random.default_rng(7 + (failed or 0))
    lo, hi = thr.tau_limits()
    for _ in range(5):
        tau = rng.uniform(-0.1, 0.1, 5) * np.minimum(-lo, hi)
        k = float(rng.uniform(-2.0, 2.0))
        got = _roll_thrusts(thr, tau, k)
        want = np.zeros(NTHR)
        want[rest] = np.linalg.lstsq(b6, np.append(tau, k), rcond=None)[0]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
        assert np.allclose(thr.B @ got, tau, atol=1e-9) and abs(k_row @ got - k) < 1e-9
        if failed is not None:
            assert got[failed] == 0.0


def test_without_roll_beside_the_five_rows_the_row_yields():
    """A set whose five rows use all its roll (only two vertical thrusters, on one side each:
    heave and pitch take both) keeps the five rows exact and is the limit of a weighted least
    squares with the roll row's weight going to zero."""
    thr = Thrusters("double", 0.0, vehicle=BLUE)
    gain = np.ones(NTHR)
    gain[[4, 7]] = 0.0  # front starboard and aft port vertical dead: 6 and 7 are left
    assert thr.set_health(gain)
    rest = [i for i in range(NTHR) if gain[i] > 0]
    k_row = _k_row(BLUE)
    tau = np.array([10.0, -5.0, 8.0, 0.5, 1.0])
    k = 1.5
    got = _roll_thrusts(thr, tau, k)
    b5 = thr.B[:, rest]
    w = 1e-6  # the roll row's weight
    a = np.vstack([b5, w * k_row[rest]])
    want = np.zeros(NTHR)
    want[rest] = np.linalg.lstsq(a, np.append(tau, w * k), rcond=None)[0]
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6)
    assert np.allclose(thr.B @ got, tau, atol=1e-9)


def test_the_paper_chain_has_no_roll_row():
    """The paper's preset (no roll in its plant): the row is off and the commands are the core
    allocation's, bit for bit."""
    thr = Thrusters("float", 0.0, vehicle="paper")
    assert not thr.roll_row and not thr.roll_state["enabled"]
    ffi, lib = thr.ffi, thr.lib
    rng = np.random.default_rng(3)
    for _ in range(20):
        tau = rng.uniform(-40, 40, 5)
        got = thr.command(tau, roll=(0.3, -0.2))
        t = ffi.new("auvmpc_real_t[5]", [float(x) for x in tau])
        cmd = ffi.new("int16_t[8]")
        assert lib.auvmpc_alloc_commands(thr._alloc, t, cmd, ffi.NULL, ffi.NULL) == 0
        assert list(got) == list(cmd)


def test_roll_demand_is_the_clamped_pd_law():
    thr = Thrusters("float", 0.0, vehicle=BLUE)
    lib, r = thr.lib, thr._roll
    kp, kd, kmax = float(r.kp), float(r.kd), float(r.k_max)
    assert (kp, kd, kmax) == (12.0, 3.0, 15.0)  # the documented defaults (roll_alloc.h)
    assert lib.auvmpc_roll_alloc_demand(r, 0.1, -0.2) == pytest.approx(-kp * 0.1 + kd * 0.2, rel=1e-6)
    assert lib.auvmpc_roll_alloc_demand(r, -5.0, 0.0) == pytest.approx(kmax)
    assert lib.auvmpc_roll_alloc_demand(r, float("nan"), 0.0) == 0.0
    with pytest.raises(ValueError, match="roll gains"):
        Thrusters("float", 0.0, vehicle=BLUE, roll_gains=(-1.0, 1.0, 1.0))
