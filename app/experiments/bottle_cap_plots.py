"""PNGs of one bottle-cap trial per mapping: the cap's turn, the blend k and the pads' errors to their planned
places over time, and the joints (``handretarget.sim.plot.plot_trajectory``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handretarget.experiments.bottle_cap import PHASES, TARGET_DEG, Trajectory
from handretarget.experiments.exo_operator import RATE_HZ
from handretarget.human.exoskeleton.calibration import TRACKED
from handretarget.sim.plot import plot_blend, plt, save_with_joints


def plot_bottle_cap(directory: str | Path, trajectory: Trajectory) -> list[Path]:
    """``bottle_cap_<mapping>.png`` (cap turn, k, pad errors) and ``bottle_cap_<mapping>_q.png`` (joints)."""
    directory, tr = Path(directory), trajectory
    directory.mkdir(parents=True, exist_ok=True)
    has_k = bool(np.isfinite(tr.k).any())
    panels = 2 + has_k
    fig, axes = plt.subplots(panels, 1, figsize=(9, 2.3 * panels), sharex=True, squeeze=False)
    ax_cap, ax_err = axes[0, 0], axes[-1, 0]
    ax_cap.plot(tr.time_s, tr.cap_deg, lw=1.2, color="C0")
    ax_cap.axhline(TARGET_DEG, color="k", ls=":", lw=0.8)
    ax_cap.set_ylabel("cap turned (°)")
    grip = np.isin(tr.phase, [PHASES.index(p) for p in ("close", "twist")])
    for ax in axes[:, 0]:  # the strokes' grasped part, shaded
        ax.fill_between(tr.time_s, 0, 1, where=grip, color="0.9", transform=ax.get_xaxis_transform(), lw=0)
    if has_k:
        plot_blend(axes[1, 0], tr.time_s, tr.k)
    for i, digit in enumerate(TRACKED):
        ax_err.plot(tr.time_s, tr.error_m[:, i] * 1e3, lw=1.0, label=digit)
    ax_err.set_ylabel("pad to plan (mm)")
    ax_err.legend(loc="upper right", fontsize=7, ncol=3)
    ax_err.set_xlabel(f"time (s), {RATE_HZ:g} frames/s; shaded: closing and twisting")
    result = f"{TARGET_DEG:g}° at {tr.time_to_target_s:.1f} s" if tr.success else f"{tr.cap_deg[-1]:.0f}° at the limit"
    ax_cap.set_title(f"bottle cap, {tr.mapping} mapping: {result}")
    return save_with_joints(fig, directory, f"bottle_cap_{tr.mapping}", tr, RATE_HZ)
