"""Figures of the paper (Figs. 3-14) as PNG: the 3-D trajectory, per-axis
tracking, position error over time and control inputs, one figure each, with
every run of a scenario overlaid."""

from __future__ import annotations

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
    paths.append(_save(fig, out / f"{prefix}-trajectory3d.png"))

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
    paths.append(_save(fig, out / f"{prefix}-tracking.png"))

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
    paths.append(_save(fig, out / f"{prefix}-error.png"))

    fig, axes = plt.subplots(5, 1, figsize=(8, 9), sharex=True)
    for r in runs:
        for i in range(5):
            axes[i].step(r.log["t_samples"], r.log["tau_samples"][:, i], where="post", lw=1, label=_label(r))
    for i in range(5):
        axes[i].set_ylabel(TAU_LABELS[i], fontsize=8)
        axes[i].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{prefix}: control inputs")
    paths.append(_save(fig, out / f"{prefix}-inputs.png"))
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
