"""The stm32f405 board (firmware/ports/stm32f405, docs/firmware-stm32.md):
its image builds warning-free (-Werror) with .elf, .bin, .hex and a
footprint within the part; the QEMU 7.2 netduinoplus2 image boots, says it
found no RCC (emulation), and stops in order; a 30 s processor-in-the-loop
run of paper-current through it (MAVLink on USART1, SLCAN on USART2) keeps
the lockstep, is within 2 % of the float32 SIL run with thrusters and
reports its cost in 168 MHz ticks; its RawCommands equal the mps2-an386
image's on the same run.
"""
from __future__ import annotations

import json
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
import pil_bench  # noqa: E402

OUT = ROOT / "build" / "stm32f405"
ELF, QEMU_ELF = OUT / "auvmpc-fw.elf", OUT / "auvmpc-fw-qemu.elf"
MPS2_ELF = ROOT / "build" / "mps2-an386" / "auvmpc-fw.elf"
RUNNER = ROOT / "firmware" / "ports" / "mps2-an386" / "tools" / "qemu_run.py"
QEMU = shutil.which("qemu-system-arm")
needs_qemu = pytest.mark.skipif(QEMU is None, reason="qemu-system-arm is not installed (make sysdeps installs it)")


@pytest.fixture(scope="module")
def images() -> dict:
    r = subprocess.run(["make", "-s", "stm32f405-fw", "stm32f405-can-fw", "mps2-an386-fw"], cwd=ROOT, capture_output=True, text=True,
                       timeout=900, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads((OUT / "auvmpc-fw.footprint.json").read_text())


def _symbol(elf: Path, name: str) -> int:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    m = re.search(rf"^([0-9a-f]+) \w {re.escape(name)}$", out, re.M)
    assert m, f"{name} not in {elf}"
    return int(m.group(1), 16)


def test_image_builds_with_bin_hex_and_a_footprint_within_the_part(images):
    fp = images
    for ext in (".elf", ".bin", ".hex"):
        assert (OUT / f"auvmpc-fw{ext}").stat().st_size > 10_000, ext
    assert (OUT / "auvmpc-fw.hex").read_text().startswith(":")
    assert 50_000 < fp["flash_bytes"] < 768 * 1024
    assert fp["static_ram_bytes"] < 184 * 1024
    assert fp["stack_worst_bytes"] is not None and fp["stack_worst_bytes"] <= fp["stack_reserved_bytes"]
    assert fp["stack_preempting_bytes"] > 0  # SysTick (the poll watchdog) counted on top of the USART handlers
    assert not fp["problems"] and not fp["forbidden_symbols"]
    # The make target that checks the limits passes.
    r = subprocess.run(["make", "-s", "stm32f405-footprint"], cwd=ROOT, capture_output=True, text=True, check=False)
    assert r.returncode == 0 and "footprint: OK" in r.stdout, r.stdout + r.stderr


def test_hot_data_in_ccm_and_the_usart_rings_in_sram(images):
    secs = images["sections"]
    assert secs[".auvmpc_stack"]["addr"] == 0x10000000  # the main stack: CCM
    ccm = secs[".ccm_bss"]
    assert 0x10000000 <= ccm["addr"] and ccm["addr"] + ccm["size"] <= 0x10010000 and ccm["size"] > 16_000
    # the core library's work areas are CCM, the rings a DMA stream could serve are SRAM
    rings = _symbol(ELF, "auvmpc_usarts")
    assert 0x20000000 <= rings < 0x20020000
    link = _symbol(ELF, "auvmpc_fw_link")
    assert 0x10000000 <= link < 0x10010000
    # The QEMU 7.2 image: the same layout with the CCM region moved to 0x20020000.
    assert 0x20020000 <= _symbol(QEMU_ELF, "auvmpc_fw_link") < 0x20030000
    assert _symbol(QEMU_ELF, "auvmpc_usarts") == rings


def test_can_variant_puts_the_link_on_bxcan_instead_of_slcan(images):
    elf = ROOT / "build" / "stm32f405-can" / "auvmpc-fw.elf"
    syms = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    names = {line.split()[-1] for line in syms.splitlines() if line.strip()}
    assert {"auvmpc_bxcan_init", "auvmpc_bxcan_poll", "auvmpc_hal_can_send", "auvmpc_can_link_actuator"} <= names
    assert not names & {"auvmpc_can_slcan_init", "auvmpc_slcan_feed"}  # the SLCAN seam is left out
    plain = subprocess.run(["arm-none-eabi-nm", str(ELF)], capture_output=True, text=True, check=True).stdout
    assert "auvmpc_slcan_feed" in plain and "auvmpc_bxcan_init" not in plain
    fp = json.loads((elf.parent / "auvmpc-fw.footprint.json").read_text())
    assert fp["stack_worst_bytes"] is not None and not fp["problems"] and fp["flash_bytes"] < 768 * 1024


@needs_qemu
def test_boots_detects_emulation_and_stops_in_order(images, tmp_path):
    proc = subprocess.Popen([sys.executable, str(RUNNER), "--elf", str(QEMU_ELF), "--machine", "netduinoplus2",
                             "--storage", str(tmp_path / "fw.storage")], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        first = proc.stdout.readline()
        assert re.match(r"auvmpc-fw: mavlink tcp:127\.0\.0\.1:\d+ can tcp:127\.0\.0\.1:\d+", first), first
        proc.send_signal(signal.SIGTERM)
        out = proc.stdout.read()  # to the end (the runner exits): the lines readline() buffered included
        err = proc.stderr.read()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "auvmpc: stm32f405 firmware up" in out
    assert "no RCC (emulation)" in out
    assert "parameter storage in RAM at 0x2001F000" in out
    assert out.rstrip().endswith("auvmpc-fw: stopped"), out
    # the emulation's RAM image is written back (4 KiB), with no image in it: nothing was saved
    assert (tmp_path / "fw.storage").stat().st_size == 4096
    assert (tmp_path / "fw.storage").read_bytes()[:4] != b"PTSE"


@needs_qemu
def test_parameters_survive_a_restart_through_the_runners_storage(images, tmp_path):
    """Under emulation the board keeps its parameters in a RAM image that QEMU's runner saves to
    --storage when QEMU ends and preloads at the next start: a parameter read at start-up only
    (VEHICLE) set in one run is in force in the next, as with the flash store on the part. A BlueROV2
    Heavy run through hil_sim (which stores VEHICLE, then restarts the board) then flies that preset:
    before, the board came back as the paper vehicle and drifted metres off station."""
    from hil_sim import HilConfig
    from hil_sim.runner import _Link

    link = _Link(HilConfig(firmware=str(QEMU_ELF), target="stm32f405"), vehicle=1)  # store, restart
    try:
        values, _ = link.read_params()
        image = Path(link._state.name) / "board.storage"
        saved = image.read_bytes()
    finally:
        link.close()
        link.remove_state()
    assert values["VEHICLE"] == 1.0, values["VEHICLE"]  # the BlueROV2 Heavy, kept across the restart
    assert len(saved) == 4096 and saved[:4] == b"PTSE"
    d = tmp_path / "run"
    d.mkdir()
    r = hil_sim("--target", "stm32f405", "--firmware", str(QEMU_ELF), "--scenario", "bluerov2-station",
                "--duration", "25", "--odometry-every", "2", "--json", str(d / "run.json"))
    assert r.returncode == 0, r.stdout + r.stderr
    err = json.loads((d / "run.json").read_text())["metrics"]["position_error"]
    assert err["max"] < 0.01, err  # measured mean 0.0002 m (with the paper vehicle's model: 8.5 m)


def hil_sim(*args: str, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hil_sim", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, check=False)


@pytest.fixture(scope="module")
def pil(images, tmp_path_factory):
    d = tmp_path_factory.mktemp("pil-stm32")
    r = hil_sim("--target", "stm32f405", "--firmware", str(QEMU_ELF), "--scenario", "paper-current",
                "--duration", "30", "--odometry-every", "10", "--parity", "--json", str(d / "run.json"),
                "--tlog", str(d / "run.tlog"))
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads((d / "run.json").read_text()), d / "run.tlog", r.stdout


@needs_qemu
def test_pil_keeps_the_lockstep_and_is_within_2_percent_of_sil(pil):
    doc, _, out = pil
    assert doc["error"] is None and doc["steps_done"] == 600
    assert doc["config"]["target"] == "stm32f405"
    lk = doc["link"]
    assert lk["odometry_sent"] == 61 and lk["can"]["raw_commands"] == 61
    assert lk["firmware_link_stats"]["odometry_received"] == 61
    assert 0 < doc["metrics"]["position_error"]["mean"] < 0.01
    assert doc["parity"]["mean_error_rel_diff_sil_thrusters"] < 0.02
    assert "| paper-current | HIL stm32f405 |" in out


@needs_qemu
def test_pil_cost_counted_in_168_mhz_ticks_and_stack_painted_within_the_bound(pil, images):
    _, tlog, _ = pil
    rows = pil_bench.step_costs(pil_bench.mpc_statuses(tlog))
    assert len(rows) == 60
    assert {r["clock_hz"] for r in rows} == {168_000_000}
    for r in rows:
        assert all(r[p] > 0 for p in pil_bench.PARTS), r
    s = pil_bench.summarize(rows)
    assert abs(s["instructions_per_tick"] - 1000 / 168) < 1e-9
    assert 100_000 < s["total"]["instructions"]["median"] < 5_000_000, s
    painted = s["stack_painted_max_bytes"]
    assert 1000 < painted <= images["stack_worst_bytes"], (painted, images["stack_worst_bytes"])


@needs_qemu
def test_raw_commands_equal_the_mps2_images(images):
    from auvmpc import scenarios

    from hil_sim.runner import HilConfig, run

    scn = scenarios.load("paper-current")
    a = run(scn, HilConfig(target="qemu", firmware=str(MPS2_ELF), duration=10.0, odometry_every=10))
    b = run(scn, HilConfig(target="stm32f405", firmware=str(QEMU_ELF), duration=10.0, odometry_every=10))
    assert a.error is None and b.error is None, (a.error, b.error)
    assert np.abs(a.log["cmd"]).max() > 0
    np.testing.assert_array_equal(a.log["cmd"], b.log["cmd"])
    np.testing.assert_array_equal(a.log["eta"], b.log["eta"])


@pytest.fixture(scope="module")
def small_ring_images(tmp_path_factory) -> Path:
    """Both boards' images with 128-byte receive rings (board.h), built into
    their own BUILD directory: one ODOMETRY frame overfills them."""
    build = tmp_path_factory.mktemp("small-ring")
    r = subprocess.run(["make", "-s", f"BUILD={build}", "BOARD_EXTRA_CFLAGS=-DAUVMPC_BOARD_RX_RING=128u",
                        "stm32f405-fw", "mps2-an386-fw"], cwd=ROOT, capture_output=True, text=True, timeout=900, check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    return build


@needs_qemu
@pytest.mark.parametrize("target,elf", [("stm32f405", "stm32f405/auvmpc-fw-qemu.elf"),
                                        ("qemu", "mps2-an386/auvmpc-fw.elf")])
def test_receive_rings_smaller_than_a_frame_throttle_without_loss_or_wedge(small_ring_images, target, elf, tmp_path):
    """The drivers' full-ring path: the handler stops taking bytes while the
    ring is full and read() takes them up again. QEMU 7.2's STM32 USART keeps
    its interrupt line high until DR is read, so the stm32f405 driver masks
    the line at the NVIC as well; without that its handler re-entered forever
    and the image stopped answering at step 0 here (and, with the 1024-byte
    rings, at a random step of a PIL flight on a loaded machine)."""
    r = hil_sim("--target", target, "--firmware", str(small_ring_images / elf), "--scenario", "paper-current",
                "--duration", "20", "--odometry-every", "10", "--json", str(tmp_path / "run.json"))
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["error"] is None and doc["steps_done"] == 400
    lk = doc["link"]
    assert lk["can"]["raw_commands"] == 41 and lk["firmware_link_stats"]["odometry_received"] == 41
    assert lk["firmware_link_stats"]["rx_bad_crc"] == 0  # no byte lost inside a frame
    assert 0 < doc["metrics"]["position_error"]["mean"] < 0.01
