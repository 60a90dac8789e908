"""Processor-in-the-loop: the Cortex-M4F firmware ELF under QEMU (mps2-an386,
-icount shift=0) in hil_sim's closed loop, MAVLink on UART0 and SLCAN on
UART1 over loopback TCP (docs/pil.md).

* a 30 s smoke run of paper-current: heartbeat, the parameter list,
  RawCommands for every ODOMETRY, a shrinking tracking error, the per-step
  cost in AUVMPC_MPC_STATUS, parity with the float32 SIL run;
* ODOMETRY once per control step gives the same commands as every plant step;
* with navigation noise and one ODOMETRY per control step, the in-process
  reference given the same ODOMETRY times (the estimator in both) within float
  rounding; the reference fed every solution far from it;
* a control step longer than the watchdog (a stuck solver) stops the run with
  the firmware's fault report;
* the cost summary of bench/pil_bench.py.
"""
from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import pil_bench

ELF = ROOT / "build" / "mps2-an386" / "auvmpc-fw.elf"
WD_ELF = ROOT / "build" / "mps2-an386" / "auvmpc-fw-wd100us.elf"
QEMU = shutil.which("qemu-system-arm")
needs_qemu = pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")


@pytest.fixture(scope="module")
def elfs() -> tuple[Path, Path]:
    subprocess.run(["make", "-s", "firmware", "m4-wd"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    return ELF, WD_ELF


def hil_sim(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hil_sim", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, check=False)


def tlog_messages(tlog: Path, types: list[str]) -> list:
    from auvmpc.monitor import load_dialect
    from pymavlink import mavutil

    load_dialect()
    log = mavutil.mavlink_connection(str(tlog), dialect="auvmpc")
    out = []
    try:
        while (m := log.recv_match(type=types)) is not None:
            out.append(m)
    finally:
        log.close()
    return out


class GroundStation(threading.Thread):
    """A pymavlink ground station on hil_sim's --gcs link: once the vehicle
    talks, it asks for a HEARTBEAT (MAV_CMD_REQUEST_MESSAGE), since the
    firmware's 1 Hz heartbeat runs on its own clock, which under QEMU moves
    slower than the wall clock (docs/pil.md), and a short run may see none."""

    def __init__(self):
        super().__init__(daemon=True)
        from auvmpc.monitor import load_dialect
        from pymavlink import mavutil

        load_dialect()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.port}", dialect="auvmpc",
                                               source_system=254, source_component=190)
        self.seen: list = []
        self.stop = threading.Event()

    def run(self) -> None:
        asked = 0.0
        while not self.stop.is_set():
            m = self.conn.recv_match(blocking=True, timeout=0.2)
            if m is None or m.get_type() == "BAD_DATA":
                continue
            self.seen.append(m)
            beat = any(x.get_type() == "HEARTBEAT" for x in self.seen)
            if not beat and time.monotonic() - asked > 1.0:
                self.conn.mav.command_long_send(1, 1, 512, 0, 0, 0, 0, 0, 0, 0, 0)  # REQUEST_MESSAGE HEARTBEAT
                asked = time.monotonic()

    def close(self) -> None:
        self.stop.set()
        self.join(timeout=2)
        self.conn.close()


@pytest.fixture(scope="module")
def smoke(elfs, tmp_path_factory):
    d = tmp_path_factory.mktemp("pil")
    gcs = GroundStation()
    gcs.start()
    try:
        r = hil_sim("--target", "qemu", "--firmware", str(elfs[0]), "--scenario", "paper-current", "--duration", "30",
                    "--odometry-every", "10", "--parity", "--json", str(d / "run.json"), "--tlog", str(d / "run.tlog"),
                    "--gcs", f"udpout:127.0.0.1:{gcs.port}")
    finally:
        gcs.close()
    assert r.returncode == 0, r.stdout + r.stderr
    return SimpleNamespace(doc=json.loads((d / "run.json").read_text()), tlog=d / "run.tlog", out=r.stdout,
                           gcs=gcs.seen)


@needs_qemu
def test_smoke_heartbeat_parameters_and_raw_commands(smoke):
    doc = smoke.doc
    assert doc["error"] is None and doc["steps_done"] == 600
    assert doc["config"]["target"] == "qemu"
    fw = [m for m in tlog_messages(smoke.tlog, ["HEARTBEAT", "PARAM_VALUE"]) if m.get_srcSystem() == 1]
    beats = [m for m in fw if m.get_type() == "HEARTBEAT"]
    assert beats and all(m.type == 12 for m in beats)  # MAV_TYPE_SUBMARINE
    # the ground station on the --gcs link saw the vehicle too
    assert any(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 for m in smoke.gcs)
    assert any(m.get_type() == "AUVMPC_MPC_STATUS" for m in smoke.gcs)
    params = [m for m in fw if m.get_type() == "PARAM_VALUE"]
    count = params[0].param_count
    assert count > 50 and {m.param_index for m in params if m.param_index < 65535} == set(range(count))
    # one RawCommand per ODOMETRY (60 in the loop, 1 in the set-up), counted on both sides
    lk = doc["link"]
    assert lk["odometry_sent"] == 61
    assert lk["can"]["raw_commands"] == 61
    assert lk["firmware_link_stats"]["odometry_received"] == 61
    assert "| paper-current | HIL qemu |" in smoke.out


@needs_qemu
def test_smoke_tracking_error_shrinks_and_parity(smoke):
    steps = pil_bench.step_costs(pil_bench.mpc_statuses(smoke.tlog))
    err = np.array([r["tracking_error"] for r in steps])
    assert len(err) == 60
    assert err[0] > 4.0  # starts 5 m off the spiral
    assert err[-10:].max() < 0.05 < err[:10].min()
    assert err[-10:].mean() < err[:10].mean() / 50
    pe = smoke.doc["metrics"]["position_error"]
    assert 0 < pe["mean"] < 0.01
    p = smoke.doc["parity"]
    assert p["mean_error_rel_diff_sil_thrusters"] < 0.02  # the float32 SIL run with the thrusters


@needs_qemu
def test_smoke_reports_the_cost_of_each_step(smoke):
    rows = pil_bench.step_costs(pil_bench.mpc_statuses(smoke.tlog))
    assert {r["clock_hz"] for r in rows} == {25_000_000}, rows
    for r in rows:
        assert all(r[p] > 0 for p in pil_bench.PARTS), r
        assert r["inner"] > r["alloc"] and r["outer"] > r["alloc"], r
        assert 1000 < r["stack_used"] < 4096, r
    s = pil_bench.summarize(rows)
    assert s["instructions_per_tick"] == 40, s
    # a step costs about half a million instructions (docs/pil.md): far from zero, far from the 200 ms watchdog
    assert 200_000 < s["total"]["instructions"]["median"] < 5_000_000, s


@needs_qemu
def test_odometry_once_per_control_step_gives_the_same_commands(elfs):
    from auvmpc import scenarios

    from hil_sim.runner import HilConfig, run

    scn = scenarios.load("paper-current")
    a = run(scn, HilConfig(target="qemu", firmware=str(elfs[0]), duration=4.0))
    b = run(scn, HilConfig(target="qemu", firmware=str(elfs[0]), duration=4.0, odometry_every=10))
    assert a.error is None and b.error is None, (a.error, b.error)
    assert a.link["odometry_sent"] == 81 and b.link["odometry_sent"] == 9
    assert np.abs(a.log["cmd"]).max() > 0
    np.testing.assert_array_equal(a.log["cmd"], b.log["cmd"])
    np.testing.assert_array_equal(a.log["eta"], b.log["eta"])


@needs_qemu
def test_pil_with_navigation_noise_follows_sil_given_the_same_odometry_stream(elfs):
    # One ODOMETRY per control step: the firmware's estimator fuses 2 Hz of the 10 Hz navigation.
    # The reference (target sil, what hil_sim --parity compares with) given the same ODOMETRY times
    # fuses the same solutions; the M4F's float differs from the host's in the last bits (newlib's
    # sinf/cosf against glibc's: also without navigation noise the commands part after about 20
    # steps), so the commands are close, not equal. The reference fed every solution (10 Hz, what the
    # comparison used before) flies another estimate from the first step on.
    from auvmpc import scenarios

    from hil_sim.runner import HilConfig, run

    scn = scenarios.load("paper-current-nav")
    pil = run(scn, HilConfig(target="qemu", firmware=str(elfs[0]), duration=40.0, odometry_every=10,
                             step_timeout=20.0))
    same = run(scn, HilConfig(target="sil", duration=40.0, odometry_every=10))
    dense = run(scn, HilConfig(target="sil", duration=40.0))
    assert pil.error is None, pil.error
    assert pil.config["parameters"]["EST_ENABLE"] == 1.0
    assert pil.link["odometry_sent"] == 81
    cmd = pil.log["cmd_samples"].astype(int)
    assert cmd.shape == (80, 8) and np.abs(cmd).max() > 1000
    d_same = np.abs(cmd - same.log["cmd_samples"].astype(int)).max(axis=1)
    d_dense = np.abs(cmd - dense.log["cmd_samples"].astype(int)).max(axis=1)
    assert d_same[:6].max() == 0  # bit for bit until the first rounding difference (measured: step 6)
    assert d_same.max() <= 200  # measured 47 counts of 32767
    assert d_dense.max() > 1000  # measured 3156
    e_pil, e_same, e_dense = (r.metrics["position_error"]["mean"] for r in (pil, same, dense))
    assert abs(e_pil - e_same) <= 0.01 * e_same  # measured 0.1 %
    assert abs(e_pil - e_dense) > 0.3 * e_dense  # measured 0.0228 against 0.0120 m


@needs_qemu
def test_stuck_solver_stops_the_run_with_the_watchdog_report(elfs, tmp_path):
    # The 0.1 ms watchdog of this build fires inside the first control step
    # (the cold first step is about 0.5 M instructions = 0.5 ms, docs/pil.md), as it would
    # on a solver that never returns.
    out = tmp_path / "wd.json"
    r = hil_sim("--target", "qemu", "--firmware", str(elfs[1]), "--scenario", "paper-current", "--duration", "10",
                "--odometry-every", "10", "--json", str(out), timeout=60)
    assert r.returncode == 1
    assert "AUVMPC-FAULT type=Watchdog" in r.stderr
    assert "Traceback" not in r.stderr
    doc = json.loads(out.read_text())
    assert doc["error_kind"] == "firmware_fault"
    assert "type=Watchdog" in doc["error"] and "pc=0x" in doc["error"]
    assert doc["steps_done"] == 0


def test_bench_summary_of_step_costs():
    def status(step, outer, inner, clock=25_000_000):
        return SimpleNamespace(step=step, cost_clock_hz=clock, ref_ticks=10, outer_ticks=outer, inner_ticks=inner,
                               alloc_ticks=5, io_ticks=1, stack_used=3000, tracking_error=0.1)

    st = {0: status(0, 0, 0), 1: status(1, 100, 300), 2: status(2, 200, 100), 3: status(3, 300, 200)}
    rows = pil_bench.step_costs(st)
    assert [r["step"] for r in rows] == [1, 2, 3]  # step 0 ran no loop (disarmed)
    s = pil_bench.summarize(rows)
    assert s["outer"]["ticks"] == {"min": 100, "median": 200, "max": 300}
    assert s["outer"]["instructions"] == {"min": 4000, "median": 8000, "max": 12000}
    assert s["total"]["ticks"] == {"min": 316, "median": 416, "max": 516}
    with pytest.raises(ValueError, match="no control step"):
        pil_bench.summarize([])


def test_bench_full_steps_side_by_side():
    def doc(scenario, target, lo, med, hi):
        return {"scenario": scenario, "target": target,
                "cost": {"steps": 3, "total": {"instructions": {"min": lo, "median": med, "max": hi}}}}

    table = pil_bench.side_by_side([doc("paper-current-nav", "qemu", 240_000, 247_500, 500_000),
                                    doc("/tmp/x/bluerov2-station-fault.toml", "qemu", 230_000, 262_500, 300_000)])
    rows = [ln for ln in table.splitlines() if ln.startswith("| ") and "scenario" not in ln]
    assert rows == ["| paper-current-nav | qemu | 3 | 240,000 | 247,500 | 500,000 | 0.990x |",
                    "| bluerov2-station-fault | qemu | 3 | 230,000 | 262,500 | 300,000 | 1.050x |"]
    assert f"{pil_bench.BUDGET_INSTRUCTIONS:,}" in table


def test_odometry_every_that_does_not_divide_the_sample_is_refused():
    r = hil_sim("--target", "qemu", "--scenario", "paper-current", "--odometry-every", "3", timeout=60)
    assert r.returncode == 2
    assert "odometry_every: expected a divisor of ts / plant.dt = 10, got 3" in r.stderr
    assert "Traceback" not in r.stderr
