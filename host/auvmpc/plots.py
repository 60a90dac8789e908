"""Figures of the paper (Figs. 3-14) as PNG: the 3-D trajectory, per-axis
tracking, position error over time and control inputs (with their hard bounds),
one figure each, with every run of a scenario overlaid; then attitude and
velocity against their commands, and the water current. Also a campaign's
figures (:func:`campaign_figures`)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from .metrics import tracking_errors
from .sil import RunResult

TAU_LABELS = ("tau_u (N)", "tau_v (N)", "tau_w (N)", "tau_q (N m)", "tau_r (N m)")


def _label(r: RunResult) -> str:
    mode = r.config.get("mode")
    name = r.controller + (f" ({mode})" if mode else "")
    if r.controller == "dlmpc" and not r.config.get("current_told", True):
        name += ", not told"
    return name


def plot_runs(runs: Sequence[RunResult], out_dir: str | Path, prefix: str | None = None) -> list[Path]:
    """Write the four figures for runs of one scenario; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    prefix = prefix or runs[0].scenario
    paths = []
    ref = runs[0].log

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(ref["eta_d"][:, 0], ref["eta_d"][:, 1], ref["eta_d"][:, 2], "k-", lw=2, label="reference")
    for r in runs:
        ax.plot(r.log["eta"][:, 0], r.log["eta"][:, 1], r.log["eta"][:, 2], lw=1, label=_label(r))
    ax.set_xlabel("x north (m)")
    ax.set_ylabel("y east (m)")
    ax.set_zlabel("z down (m)")
    ax.invert_zaxis()
    ax.set_title(f"{prefix}: 3-D trajectory")
    ax.legend(fontsize=7)
    paths.append(_save(fig, out / f"{file_stem(prefix)}-trajectory3d.png"))

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, name in enumerate(("x (m)", "y (m)", "z (m)")):
        axes[i].plot(ref["t"], ref["eta_d"][:, i], "k-", lw=2, label="reference")
        for r in runs:
            axes[i].plot(r.log["t"], r.log["eta"][:, i], lw=1, label=_label(r))
        axes[i].set_ylabel(name)
        axes[i].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: position tracking")
    paths.append(_save(fig, out / f"{file_stem(prefix)}-tracking.png"))

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for r in runs:
        err = tracking_errors(r.log["eta"], r.log["eta_d"])
        axes[0].plot(r.log["t"], np.linalg.norm(err[:, :3], axis=1), lw=1, label=_label(r))
        axes[1].semilogy(r.log["t"], np.maximum(np.linalg.norm(err[:, :3], axis=1), 1e-5), lw=1)
    start = runs[0].config["metric_start"]
    for a in axes:
        a.axvline(start, color="grey", ls=":", lw=1)
        a.grid(True, alpha=0.3)
    axes[0].set_ylabel("|p - p_d| (m)")
    axes[1].set_ylabel("|p - p_d| (m, log)")
    axes[1].set_xlabel("t (s)")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{prefix}: position error (metrics from t = {start:g} s)")
    paths.append(_save(fig, out / f"{file_stem(prefix)}-error.png"))

    fig, axes = plt.subplots(5, 1, figsize=(8, 9), sharex=True)
    for r in runs:
        for i in range(5):
            axes[i].step(r.log["t_samples"], r.log["tau_samples"][:, i], where="post", lw=1, label=_label(r))
    _bound_lines(axes, [tau_bounds(r) for r in runs])
    for i in range(5):
        axes[i].set_ylabel(TAU_LABELS[i], fontsize=8)
        axes[i].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: control inputs (dashed: the hard bounds)")
    paths.append(_save(fig, out / f"{file_stem(prefix)}-inputs.png"))
    paths.append(_attitude_velocity(runs, out, prefix))
    paths.append(_current(runs, out, prefix))
    if any("est_eta_samples" in r.log for r in runs):
        paths.append(_estimate(runs, out, prefix))
    return paths


def _estimate(runs: Sequence[RunResult], out: Path, prefix: str) -> Path:
    """Position of the navigation and of the state estimator's estimate (what the controller was given),
    each less the true position at the control steps (docs/estimator.md)."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for r in runs:
        lg = r.log
        if "est_eta_samples" not in lg:
            continue
        ts = lg["t_samples"]
        k = np.clip(np.searchsorted(lg["t"], ts - 1e-9), 0, len(lg["t"]) - 1)
        truth = lg["eta"][k]
        for i, name in enumerate(("x (m)", "y (m)", "z (m)")):
            axes[i].plot(ts, lg["nav_eta_samples"][:, i] - truth[:, i], ".", ms=2, alpha=0.5,
                         label=f"{_label(r)}: navigation - truth")
            axes[i].plot(ts, lg["est_eta_samples"][:, i] - truth[:, i], lw=1, label=f"{_label(r)}: estimate - truth")
            axes[i].set_ylabel(name, fontsize=8)
            axes[i].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: state estimate and navigation against the true position")
    return _save(fig, out / f"{prefix}-estimate.png")


NU_LABELS = ("u (m/s)", "v (m/s)", "w (m/s)", "q (rad/s)", "r (rad/s)")


def tau_bounds(r: RunResult) -> tuple[np.ndarray, np.ndarray] | None:
    """The hard bounds on tau of a run: the inner loop's u_min / u_max (MPCs), TAU_MAX (TSMC clips there)."""
    inner = r.config.get("settings", {}).get("inner")
    if inner is not None and "u_max" in inner:
        return np.asarray(inner["u_min"], dtype=float), np.asarray(inner["u_max"], dtype=float)
    if r.controller == "tsmc":
        from .controllers import TAU_MAX

        return -TAU_MAX, TAU_MAX.copy()
    return None


def nu_cmd_bounds(r: RunResult) -> tuple[np.ndarray, np.ndarray] | None:
    """The outer loop's bounds on the velocity command (u_min / u_max), when it has them."""
    outer = r.config.get("settings", {}).get("outer")
    if outer is not None and "u_max" in outer:
        return np.asarray(outer["u_min"], dtype=float), np.asarray(outer["u_max"], dtype=float)
    return None


def _bound_lines(axes, bounds) -> None:
    seen = set()
    for b in bounds:
        if b is None:
            continue
        lo, hi = b
        for i, ax in enumerate(axes):
            for v in (lo[i], hi[i]):
                if abs(v) < 1e29 and (i, float(v)) not in seen:
                    seen.add((i, float(v)))
                    ax.axhline(v, color="tab:red", ls="--", lw=0.8, alpha=0.7)


def _attitude_velocity(runs: Sequence[RunResult], out: Path, prefix: str) -> Path:
    """Pitch and yaw against the reference; body velocities against the outer loop's command."""
    ref = runs[0].log
    fig, axes = plt.subplots(7, 1, figsize=(8, 12), sharex=True)
    for j, (i, name) in enumerate(((3, "theta (rad)"), (4, "psi (rad)"))):
        axes[j].plot(ref["t"], ref["eta_d"][:, i], "k-", lw=2, label="reference")
        for r in runs:
            axes[j].plot(r.log["t"], r.log["eta"][:, i], lw=1, label=_label(r))
        axes[j].set_ylabel(name, fontsize=8)
    for i in range(5):
        ax = axes[2 + i]
        for n, r in enumerate(runs):
            line = ax.plot(r.log["t"], r.log["nu"][:, i], lw=1, label=_label(r))[0]
            if "nu_cmd_samples" in r.log:
                ax.step(r.log["t_samples"], r.log["nu_cmd_samples"][:, i], where="post", lw=0.8, ls=":",
                        color=line.get_color(), label=f"{_label(r)}: command" if i == 0 else None)
        ax.set_ylabel(NU_LABELS[i], fontsize=8)
    _bound_lines(axes[2:], [nu_cmd_bounds(r) for r in runs])
    for a in axes:
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[2].legend(fontsize=6, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: attitude against the reference,\nvelocity (over ground) against the outer "
                 "loop's command (dotted; dashed: its bounds)", fontsize=9)
    return _save(fig, out / f"{file_stem(prefix)}-attitude-velocity.png")


def _current(runs: Sequence[RunResult], out: Path, prefix: str) -> Path:
    """The water current (NED) the plant met, and what each controller used (told or estimated)."""
    ref = runs[0].log
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for i, name in enumerate(("north (m/s)", "east (m/s)", "down (m/s)")):
        axes[i].plot(ref["t"], ref["current"][:, i], "k-", lw=1.5, label="current (plant)")
        for r in runs:
            if "current_used_samples" in r.log:
                told = r.config.get("current_told", False)
                axes[i].step(r.log["t_samples"], r.log["current_used_samples"][:, i], where="post", lw=1,
                             label=f"{_label(r)}: {'told' if told else 'estimate'}")
        axes[i].set_ylabel(name, fontsize=8)
        axes[i].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: water current")
    return _save(fig, out / f"{file_stem(prefix)}-current.png")


#: Longest figure file stem (the suffix such as "-attitude-velocity.png" comes on top).
STEM_MAX = 100


def file_stem(prefix: str) -> str:
    """A figure file stem from a run's label: letters, digits, '.', '_', '+', '-' only (anything else,
    '/' included, becomes '_'), no leading dot, at most STEM_MAX characters. So a figure always lands
    in the --plot folder, whatever the scenario's name says."""
    stem = re.sub(r"[^A-Za-z0-9._+-]", "_", str(prefix)).lstrip(".")[:STEM_MAX]
    return stem or "run"


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


# ------------------------------------------------------------------ campaigns


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def campaign_figures(spec, rows: Sequence[dict], out_dir: str | Path) -> list[Path]:
    """A campaign's figures: the mean error's CDF per controller (one panel per scenario),
    the mean error over each sampled parameter with the failed runs marked, the grid as a heat map."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    scns = list(dict.fromkeys(r["scenario"] for r in rows))
    ctls = list(dict.fromkeys(r["controller"] for r in rows))

    fig, axes = plt.subplots(1, len(scns), figsize=(5 * len(scns), 4), squeeze=False)
    for ax, s in zip(axes[0], scns):
        for c in ctls:
            e = np.sort([r["mean_error"] for r in rows if r["scenario"] == s and r["controller"] == c
                         and _finite(r["mean_error"])])
            if e.size:
                ax.step(np.maximum(e, 1e-6), np.arange(1, e.size + 1) / e.size, where="post", label=c)
        ax.set_xscale("log")
        ax.set_xlabel("mean position error after metric_start (m)")
        ax.set_title(s, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("fraction of runs")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{spec.name}: error CDF per controller")
    paths.append(_save(fig, out / "error-cdf.png"))

    cols = [c for p in spec.params for c in p.columns() if any(_finite(r.get(c)) for r in rows)]
    if cols:
        n = len(cols)
        fig, axes = plt.subplots(1, n, figsize=(4 * n, 3.8), squeeze=False, sharey=True)
        for ax, c in zip(axes[0], cols):
            for failed, style in ((False, {"marker": ".", "color": "tab:blue", "alpha": 0.5, "label": "ok"}),
                                  (True, {"marker": "x", "color": "tab:red", "label": "failed"})):
                pts = [(r[c], r["mean_error"] if _finite(r["mean_error"]) else 1e3) for r in rows
                       if bool(r["failed"]) == failed and _finite(r.get(c))]
                if pts:
                    x, y = zip(*pts)
                    ax.scatter(x, np.maximum(y, 1e-6), s=12, **style)
            ax.set_yscale("log")
            ax.set_xlabel(c.removeprefix("sample."), fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[0][0].set_ylabel("mean error (m; non-finite at 1e3)")
        axes[0][0].legend(fontsize=7)
        nf = sum(1 for r in rows if r["failed"])
        fig.suptitle(f"{spec.name}: runs over the sampled parameters ({nf} of {len(rows)} failed)")
        paths.append(_save(fig, out / "failures.png"))

    if spec.grid:
        gcols = [f"grid.{p}" for p, _, _ in spec.grid]
        last = gcols[-1]
        xs = [repr(v) for v in spec.grid[-1][2]]
        rows_key = list(dict.fromkeys(repr([r[c] for c in gcols[:-1]]) for r in rows))
        cells = [(s, c) for s in scns for c in ctls]
        fig, axes = plt.subplots(1, len(cells), figsize=(max(4, 1.2 * len(xs) + 2) * len(cells) / 1.3,
                                                         1.8 + 0.5 * max(len(rows_key), 2)), squeeze=False)
        for ax, (s, c) in zip(axes[0], cells):
            z = np.full((len(rows_key), len(xs)), np.nan)
            for i, rk in enumerate(rows_key):
                for j, xv in enumerate(xs):
                    cell = [r["mean_error"] for r in rows if r["scenario"] == s and r["controller"] == c
                            and repr([r[k] for k in gcols[:-1]]) == rk and repr(r[last]) == xv
                            and _finite(r["mean_error"])]
                    if cell:
                        z[i, j] = np.median(cell)
            im = ax.imshow(np.log10(np.maximum(z, 1e-6)), aspect="auto", cmap="viridis")
            for i in range(z.shape[0]):
                for j in range(z.shape[1]):
                    if np.isfinite(z[i, j]):
                        ax.text(j, i, f"{z[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
            ax.set_xticks(range(len(xs)), [x[:12] for x in xs], fontsize=7)
            ax.set_yticks(range(len(rows_key)), [k[:24] for k in rows_key] if len(gcols) > 1 else [""], fontsize=7)
            ax.set_xlabel(last.removeprefix("grid."), fontsize=8)
            if len(gcols) > 1:
                ax.set_ylabel(", ".join(g.removeprefix("grid.") for g in gcols[:-1]), fontsize=8)
            ax.set_title(f"{s} / {c}", fontsize=8)
            fig.colorbar(im, ax=ax).set_label("log10 of the median (m)", fontsize=7)
        fig.suptitle(f"{spec.name}: grid, median mean error")
        paths.append(_save(fig, out / "grid-heatmap.png"))
    return paths
