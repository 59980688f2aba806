"""PNGs of one tapping trial per mapping: the blend k and the thumb tip's error over time, and the joints
(``handretarget.sim.plot.plot_trajectory``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handretarget.experiments.exo_operator import RATE_HZ
from handretarget.experiments.tapping import TARGETS, TOLERANCE_M, Trajectory
from handretarget.sim.plot import plot_blend, plt, save_with_joints


def plot_tapping(directory: str | Path, trajectory: Trajectory) -> list[Path]:
    """``tapping_<mapping>.png`` (k, thumb tip error) and ``tapping_<mapping>_q.png`` (joints) in ``directory``."""
    directory, tr = Path(directory), trajectory
    directory.mkdir(parents=True, exist_ok=True)
    has_k = bool(np.isfinite(tr.k).any())
    fig, axes = plt.subplots(1 + has_k, 1, figsize=(9, 2.4 * (1 + has_k)), sharex=True, squeeze=False)
    ax_err = axes[-1, 0]
    ax_err.semilogy(tr.time_s, np.maximum(tr.error_m * 1e3, 1e-2), lw=1.2)
    ax_err.axhline(TOLERANCE_M * 1e3, color="k", ls=":", lw=0.8)
    starts = np.flatnonzero(np.diff(tr.target, prepend=-1))
    for i, s in enumerate(starts):
        for ax in axes[:, 0]:
            ax.axvline(tr.time_s[s], color="0.6", lw=0.6)
        ax_err.text(tr.time_s[s], ax_err.get_ylim()[1], f" {TARGETS[tr.target[s]]}", va="top", fontsize=7)
        tap = s + round(tr.tap_time_s[i] * RATE_HZ) - 1
        ax_err.plot(tr.time_s[tap], tr.tap_error_m[i] * 1e3, "o" if tr.within[i] else "x", color="C3")
    ax_err.set_ylabel("thumb tip error (mm)")
    ax_err.set_xlabel(f"time (s), {RATE_HZ:g} frames/s")
    if has_k:
        plot_blend(axes[0, 0], tr.time_s, tr.k)
    axes[0, 0].set_title(f"tapping, {tr.mapping} mapping: taps ○ within {TOLERANCE_M * 1e3:g} mm, × not")
    return save_with_joints(fig, directory, f"tapping_{tr.mapping}", tr, RATE_HZ)
