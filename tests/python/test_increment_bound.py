"""The baselines given the designed MPC's bound on the tau increment (docs/baselines.md).

Unbounded (the paper's baselines) the TSMC asks the actuator for several times
the 50 N per sample the designed MPC may use; bounded, every increment is within
the bound from tau(-1) = 0 on, the metrics check it as a hard constraint, and
the comparison of docs/results.md ("increment bound" rows) is between control
laws on the same actuator.
"""

import json

import numpy as np
import pytest
from auvmpc import cli, scenarios, sil
from auvmpc.controllers import ConfigError, TerminalSlidingMode

pytest.importorskip("auvmpc.native")

DU = np.array([50.0, 50.0, 50.0, 10.0, 10.0])  # the paper's |d tau| per sample (the C default)


@pytest.fixture(scope="module")
def random_runs():
    scn = scenarios.load("paper-random")
    return {
        b: sil.run(scn, "tsmc", seed=5, duration=40.0, increment_bound=b) for b in (False, True)
    }


def test_the_bound_is_the_designed_mpcs(random_runs):
    assert random_runs[True].config["increment_bound"] == DU.tolist()
    assert random_runs[False].config["increment_bound"] is None
    d = sil.run(scenarios.load("paper-none"), "dlmpc", duration=21.0)
    assert d.config["increment_bound"] == DU.tolist()


def test_bounded_tsmc_keeps_every_increment_from_zero_on(random_runs):
    tau = np.asarray(random_runs[True].log["tau_samples"])
    dtau = np.abs(np.diff(np.vstack([np.zeros(5), tau]), axis=0))
    assert (dtau <= DU * (1 + 1e-9)).all()
    assert (dtau.max(axis=0)[:2] >= DU[:2] - 1e-9).all()  # and it uses the bound: the disturbance asks for more
    m = random_runs[True].metrics
    assert m["hard_constraint_violations"]["tau_increment"] == 0  # counted as a hard constraint
    assert max(m["control_effort"]["increment_max"]) <= 50.0 + 1e-9


def test_unbounded_tsmc_asks_for_more_than_the_bound(random_runs):
    m = random_runs[False].metrics
    assert "tau_increment" not in m["hard_constraint_violations"]  # not a constraint of the paper's TSMC
    # what the comparison is about: its p95 increment on x and y is above the designed MPC's bound
    assert all(v > 50.0 for v in m["control_effort"]["increment_p95"][:2])


def test_the_bound_changes_the_run(random_runs):
    a = np.asarray(random_runs[False].log["tau_samples"])
    b = np.asarray(random_runs[True].log["tau_samples"])
    assert not np.array_equal(a, b)
    # the first sample starts from tau(-1) = 0: 5 m off the path the raw TSMC jumps further
    assert np.abs(a[0, :2]).max() > 50.0 and np.abs(b[0]).max() <= 50.0 + 1e-9


def test_reset_starts_again_from_zero():
    ctl = TerminalSlidingMode()
    ctl.set_increment_bound(DU)
    traj = scenarios.load("paper-random").trajectory
    eta = np.array([0.0, 5.0, 0.0, 0.0, 0.0])
    first = ctl.step(0.0, eta, np.zeros(5), traj, None).tau
    ctl.step(0.5, eta, np.zeros(5), traj, None)
    ctl.reset()
    again = ctl.step(0.0, eta, np.zeros(5), traj, None).tau
    assert np.array_equal(first, again)
    ctl.set_increment_bound(None)
    assert np.abs(ctl.step(0.0, eta, np.zeros(5), traj, None).tau).max() > 50.0


@pytest.mark.parametrize("bad", [[50, 50, 50, 10], [50, 50, 50, 10, -1], [50, 50, float("nan"), 10, 10], "x"])
def test_a_bad_bound_names_the_key_and_value(bad):
    with pytest.raises(ConfigError, match=r"tsmc\.tau_du_max: expected a list of 5 (finite positive )?numbers, got "):
        TerminalSlidingMode().set_increment_bound(bad)


def test_the_cli_switch(tmp_path):
    out = tmp_path / "r.json"
    argv = ["sil", "--scenario", "paper-current", "--controller", "mpc", "--duration", "22", "--json", str(out)]
    assert cli.main(argv + ["--increment-bound", "yes"]) == 0
    doc = json.loads(out.read_text())
    assert doc["config"]["increment_bound"] == DU.tolist()
    assert doc["metrics"]["hard_constraint_violations"]["tau_increment"] == 0


def test_the_table_has_the_bounded_baselines_where_there_is_a_disturbance():
    labels = {s: [r["label"] for r in cli.table_runs(s)] for s in ("paper-none", "paper-random")}
    assert cli.BOUNDED_TSMC in labels["paper-random"] and cli.BOUNDED_MPC in labels["paper-random"]
    assert cli.BOUNDED_TSMC not in labels["paper-none"]
    bounded = [r for r in cli.table_runs("paper-current") if r.get("increment_bound")]
    assert {r["controller"] for r in bounded} == {"mpc", "tsmc"}
