"""A PNG of a joint trajectory: one panel per finger, limits dashed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_trajectory(
    path: str | Path,
    qpos: np.ndarray,
    joint_names: Sequence[str],
    lower: np.ndarray,
    upper: np.ndarray,
    fps: float = 30.0,
    joints_per_panel: int = 4,
) -> Path:
    """qpos (T, N) → a PNG with ⌈N / joints_per_panel⌉ panels (the Allegro: one per finger)."""
    T, N = qpos.shape
    t = np.arange(T) / fps
    panels = -(-N // joints_per_panel)
    fig, axes = plt.subplots(panels, 1, figsize=(9, 2.2 * panels), sharex=True, squeeze=False)
    for k, ax in enumerate(axes[:, 0]):
        for j in range(k * joints_per_panel, min(N, (k + 1) * joints_per_panel)):
            (line,) = ax.plot(t, qpos[:, j], lw=1.2, label=joint_names[j])
            ax.axhline(lower[j], color=line.get_color(), ls=":", lw=0.8)
            ax.axhline(upper[j], color=line.get_color(), ls=":", lw=0.8)
        ax.set_ylabel("rad")
        ax.legend(loc="upper right", fontsize=7, ncol=joints_per_panel)
    axes[-1, 0].set_xlabel(f"time (s), {fps:g} frames/s")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_blend(ax, time_s: np.ndarray, k: np.ndarray) -> None:
    """The hybrid mapper's blend k over time on ``ax`` (1 = joint mapping, 0 = Cartesian)."""
    ax.plot(time_s, k, lw=1.2, color="C2")
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("k (1 = joint)")


def save_with_joints(fig, directory: Path, stem: str, trajectory, fps: float) -> list[Path]:
    """Save ``fig`` as ``<stem>.png`` and the trajectory's joints (``qpos``, ``joint_names``, ``lower``,
    ``upper``) as ``<stem>_q.png`` in ``directory``, as experiments' plots come in pairs."""
    fig.tight_layout()
    path = directory / f"{stem}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    tr = trajectory
    return [path, plot_trajectory(directory / f"{stem}_q.png", tr.qpos, tr.joint_names, tr.lower, tr.upper, fps=fps)]
