"""The SITL runs the one simulation loop (auvmpc.simcore) behind a wall-clock
pacer: what it sends the firmware is what simcore's loop gives for the same
scenario, [navigation] included (noise, rate, latency on the plant's step),
and the run options (precision, thruster lag) reach the firmware and the
thruster chain.

The SITL runs in process here (hil_sim.sitl.Sitl) against the POSIX firmware;
the reference is simcore.simulate with a back end that answers what a
disarmed firmware answers (zero thruster commands), recording what it is
given."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from auvmpc import scenarios
from auvmpc import sil as host_sil
from auvmpc.simcore import Command, LoopSpec, control_ratio, sample_count, simulate
from auvmpc.thrusters import NTHR, Thrusters

pytestmark = pytest.mark.usefixtures("posix_fw")

SCENARIO = "paper-current-nav"  # plant.dt 0.05 s, a told current, navigation at 10 Hz with noise and latency
DURATION = 3.0


class _Recorder:
    """A back end that answers zero thruster commands and records the measurements it is given."""

    name = "zero"

    def __init__(self, ts: float, n_ref: int):
        from hil_sim.fwview import navigation_seen

        self.ts, self.n_ref = ts, n_ref
        self.decode = navigation_seen
        self.seen: list[tuple[int, np.ndarray, np.ndarray | None]] = []

    def reset(self) -> None:
        pass

    def step(self, m, traj):
        self.seen.append((m.i, m.eta.copy(), None if m.current is None else m.current.copy()))
        return Command(cmd=np.zeros(NTHR, dtype=np.int16))

    def stats(self):
        return {}

    def explain(self, exc):
        return exc

    def close(self, steps: int) -> None:
        pass


def _reference(scn, precision: str, tau: float):
    from hil_sim.sitl import plant_options_of_sitl

    ctl, _ = host_sil.build_controller(scn, "dlmpc", precision)
    ts = float(ctl.ctl.settings["ts"])
    rec = _Recorder(ts, int(ctl.ctl.settings["outer"]["np"]))
    spec = LoopSpec(scn=scn, n_samples=sample_count(DURATION, ts), sub=control_ratio(scn, ts, "ts"),
                    told=bool(scn.disturbance.told), traj=scn.trajectory, thrusters=Thrusters(precision, tau),
                    commands_tau=True, check_plant=True, seed=scn.seed, plant_options=plant_options_of_sitl())
    out = simulate(spec, rec)
    assert out.error is None
    return rec.seen


def _run_sitl(tmp_path: Path, **kw):
    from hil_sim.sitl import Sitl

    sitl = Sitl(SCENARIO, "posix", speed=20.0, state=tmp_path / "state", mavlink_port=0, udp_out=None,
                can_port=0, log=lambda s: None, **kw)
    sent: list = []
    try:
        sitl.start()
        orig = sitl.mav.send

        def send(msg):
            sent.append(msg)
            orig(msg)

        sitl.mav.send = send
        steps = sitl.run(DURATION)
        args = list(sitl.target.proc.args)
        thr_tau = sitl.esc.thr.time_constant if hasattr(sitl.esc, "thr") else None
    finally:
        assert sitl.close() == 0
    return steps, sent, args, thr_tau


def test_the_sitl_sends_what_the_simulation_core_measures(tmp_path: Path) -> None:
    scn = scenarios.load(SCENARIO)
    assert scn.navigation is not None and scn.navigation.latency_steps > 0 and scn.navigation.period_steps > 1
    steps, sent, _, _ = _run_sitl(tmp_path)
    ref = _reference(scn, "float", 0.1)
    assert steps == len(ref) == round(DURATION / scn.dt)
    odo = [m for m in sent if m.get_type() == "ODOMETRY"]
    cur = [m for m in sent if m.get_type() == "AUVMPC_WATER_CURRENT"]
    assert len(odo) == steps
    for (i, eta, _), m in zip(ref, odo, strict=True):
        assert m.time_usec == round(i * scn.dt * 1e6)
        assert (m.x, m.y, m.z) == (float(eta[0]), float(eta[1]), float(eta[2])), f"step {i}"
    # the navigation's noise and lag are in it: the same run without [navigation] (true poses) differs
    true = _reference(dataclasses.replace(scn, navigation=None), "float", 0.1)
    assert sum(m.x != float(eta[0]) for (_, eta, _), m in zip(true, odo, strict=True)) > steps // 2
    told = [(i, c) for i, _, c in ref if c is not None]
    assert len(cur) == len(told) > 0
    for (i, c), m in zip(told, cur, strict=True):
        assert m.time_usec == round(i * scn.dt * 1e6)
        assert (m.vn, m.ve) == (float(c[0]), float(c[1]))


def test_precision_and_thruster_lag_reach_the_firmware_and_the_chain(tmp_path: Path) -> None:
    steps, _, args, tau = _run_sitl(tmp_path, precision="double", thruster_tau=0.3)
    assert steps > 0
    assert Path(args[0]).name == "auvmpc-fw-double"
    assert tau == pytest.approx(0.3)
