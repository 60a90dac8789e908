"""python -m hil_sim --plot DIR: the figures of `auvmpc sil --plot` drawn from a HIL run's log (posix
firmware), with the bounds the firmware was given as their constraint lines; the progress hook of
runner.run follows the control steps; --plot naming a file is refused before the run (exit 2)."""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest
from auvmpc import campaign_cli
from auvmpc import plots as host_plots
from auvmpc.native import Controller

from hil_sim import cli
from hil_sim.firmware import find_posix_firmware

PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ("trajectory3d", "tracking", "error", "inputs", "attitude-velocity", "current")


@pytest.fixture(scope="module")
def fw() -> str:
    return str(find_posix_firmware())


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"


def _f32(v) -> np.ndarray:  # as the firmware's parameters hold them
    return np.asarray(v, dtype=np.float32).astype(float)


def _scenario(tmp_path: Path, rng: np.random.Generator) -> tuple[str, np.ndarray, np.ndarray]:
    """A 20 s spiral in a current, with seeded random (not default) bounds on tau and on the velocity command."""
    d = Controller.default_settings("float")
    tau_max = np.round(np.asarray(d["inner"]["u_max"], dtype=float) * rng.uniform(0.6, 0.9, 5), 1)
    vel_max = np.round(np.asarray(d["outer"]["u_max"], dtype=float) * rng.uniform(0.7, 0.95, 5), 2)
    p = tmp_path / "plotted.toml"
    p.write_text(
        'name = "plotted"\nduration = 20.0\nmetric_start = 10.0\nseed = 3\n[trajectory]\ntype = "spiral"\n'
        f"[disturbance]\ncurrent_ned = [0.1, {rng.uniform(-0.1, 0.1):.3f}, 0.0]\n"
        f"[controller.dlmpc.inner]\nu_min = {_fmt(-tau_max)}\nu_max = {_fmt(tau_max)}\n"
        f"[controller.dlmpc.outer]\nu_min = {_fmt(-vel_max)}\nu_max = {_fmt(vel_max)}\n", encoding="utf-8")
    return str(p), tau_max, vel_max


def test_plot_draws_the_figures_with_the_runs_bounds(tmp_path, fw, capsys, monkeypatch) -> None:
    scn, tau_max, vel_max = _scenario(tmp_path, np.random.default_rng(11))
    drawn: list = []
    real = host_plots._bound_lines

    def record(axes, bounds):  # what the figure functions were given as constraint lines
        drawn.append([None if b is None else (np.array(b[0]), np.array(b[1])) for b in bounds])
        return real(axes, bounds)

    monkeypatch.setattr(host_plots, "_bound_lines", record)
    calls: list[tuple[int, int]] = []

    @contextlib.contextmanager
    def recorder(desc, *a, **k):
        assert "plotted" in desc and "posix" in desc
        yield lambda done, total: calls.append((done, total))

    monkeypatch.setattr(campaign_cli, "terminal_progress", recorder)
    out = tmp_path / "figs" / "new"  # created by the run
    assert cli.main(["--scenario", scn, "--firmware", fw, "--plot", str(out)]) == 0
    cap = capsys.readouterr()
    for name in FIGURES:
        f = out / f"plotted-hil-posix-{name}.png"
        assert f.is_file(), cap.out
        data = f.read_bytes()
        assert data[:8] == PNG and len(data) > 5000, (f, len(data))
        assert str(f) in cap.out
    # inputs (tau) then attitude-velocity (velocity command): the bounds the firmware ran with
    assert len(drawn) == 2
    (tau_lo, tau_hi), (vel_lo, vel_hi) = drawn[0][0], drawn[1][0]
    np.testing.assert_array_equal(tau_hi, _f32(tau_max))
    np.testing.assert_array_equal(tau_lo, _f32(-tau_max))
    np.testing.assert_array_equal(vel_hi, _f32(vel_max))
    np.testing.assert_array_equal(vel_lo, _f32(-vel_max))
    # the progress hook: every control step of the loop once, in order, up to the whole run (ts 0.5 s)
    assert calls == [(k, 40) for k in range(1, 41)]
    assert "step/s" not in cap.err and "it/s" not in cap.err


def test_without_a_terminal_there_is_no_progress_output(tmp_path, fw, capsys) -> None:
    scn, _, _ = _scenario(tmp_path, np.random.default_rng(5))
    assert cli.main(["--scenario", scn, "--firmware", fw, "--duration", "5"]) == 0
    assert capsys.readouterr().err == ""


def test_plot_naming_a_file_exits_2_before_the_run(tmp_path, fw, capsys, monkeypatch) -> None:
    f = tmp_path / "figures.png"
    f.write_bytes(b"not a folder")
    monkeypatch.setattr(cli, "run", lambda *a, **k: pytest.fail("the run started"))
    assert cli.main(["--scenario", "paper-current", "--firmware", fw, "--plot", str(f)]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0, err
    assert f"--plot {f}: is a file: expected a folder" in err and "Traceback" not in err
    assert f.read_bytes() == b"not a folder"
