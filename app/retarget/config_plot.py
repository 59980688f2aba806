"""The check-config picture: the robot at its zero pose and at the retargeted fist, the human hand ×β over it.

Both hands are drawn in the robot's wrist frame, turned so that the human wrist frame as ``R_robot_human_rpy``
maps it is upright (human z, along the fingers, up; x out of the palm): where the config is right the two
hands overlap; where R is wrong the robot lies across the human hand. Arrows: the robot wrist link's axes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")  # files only, never a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from handretarget.human.keypoints import BONES  # noqa: E402
from handretarget.retarget.config_check import ConfigReport, human_keypoints  # noqa: E402
from handretarget.robot.urdf import rpy_xyz_matrix  # noqa: E402

AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")
ROBOT, TIP, HUMAN = "0.2", "tab:red", "tab:cyan"


def _views(side: Literal["right", "left"]) -> tuple[tuple[str, float, float], ...]:
    """(name, elevation, azimuth) in the upright frame: the palm side, then the thumb side (+y on a right hand)."""
    return ("palm side", 20.0, 30.0), ("thumb side", 0.0, 90.0 if side == "right" else -90.0)


def _panel(ax, p_robot, edges, tips, p_human, R_up_robot, length, limits, view, title) -> None:
    name, elev, azim = view
    if p_robot is not None:
        for a, b in edges:
            ax.plot(*p_robot[[a, b]].T, color=ROBOT, lw=2.0)
        ax.scatter(*p_robot.T, color=ROBOT, s=6, depthshade=False)
        for row, label in tips.items():
            ax.scatter(*p_robot[row], color=TIP, s=45, marker="X", depthshade=False)
            ax.text(*p_robot[row], f" {label}", color=TIP, fontsize=7)
    for a, b in BONES:
        ax.plot(*p_human[[a, b]].T, color=HUMAN, lw=1.5, alpha=0.9)
    ax.scatter(*p_human.T, color=HUMAN, s=8, depthshade=False)
    for i, colour in enumerate(AXIS_COLOURS):
        tip = R_up_robot[:, i] * length
        ax.quiver(0, 0, 0, *tip, color=colour, lw=2.0, arrow_length_ratio=0.15)
        ax.text(*tip * 1.1, "xyz"[i], color=colour, fontsize=9, weight="bold")
        ax.plot(*np.stack([np.zeros(3), np.eye(3)[i] * length * 0.8]).T, color=colour, lw=1.0, ls="--")
    lo, hi = limits
    ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]))
    ax.set_box_aspect(hi - lo, zoom=1.2)
    ax.set_proj_type("ortho")
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("out of the palm (m)", fontsize=7)
    ax.set_ylabel("toward the thumb (m)", fontsize=7)
    ax.set_zlabel("along the fingers (m)", fontsize=7)
    ax.tick_params(labelsize=6)
    if abs(elev) < 10:  # the axis toward the camera shows as a smear of ticks
        ax.set_yticklabels([])
        ax.set_ylabel("")
    ax.set_title(f"{title}, {name}", fontsize=9)


def plot_config_check(path: str | Path, report: ConfigReport, fist: dict | None) -> Path:
    """A PNG of two rows (zero pose, fist) × two views; ``fist`` from ``retarget_fist`` (None: no robot fist)."""
    config, skeleton = report.config, report.skeleton
    R_robot_human = rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3].numpy()
    beta = config.objective.beta
    human = human_keypoints(config.hand)
    p_human = {"zero": beta * human["zero"], "fist": beta * human["closing"][-1]}  # the upright frame is the human's
    up = R_robot_human.T  # robot wrist frame → upright
    p_robot = {"zero": skeleton.p_wrist_points(skeleton.q_zero()) @ up.T,
               "fist": None if fist is None else skeleton.p_wrist_points(fist["q"]) @ up.T}  # fmt: skip
    rows = {p: i for i, p in enumerate(skeleton.points)}
    tips = {rows[p]: label.removesuffix("_tip") for p, label in skeleton.tips.items()}
    angles = ", ".join(f"{f} {a:.0f}°" for f, a in report.frames.get("angles_deg", {}).items())
    if fist is None:
        fist_title = "fist: the retargeter cannot be built (see the warnings)"
    else:
        fist_title = f"human fist, retargeted (cost {fist['cost']:.3g}{'' if fist['converged'] else ', not converged'})"
    titles = {"zero": f"zero pose (fingers vs the human's: {angles})", "fist": fist_title}
    every = np.concatenate([p for p in (*p_robot.values(), *p_human.values()) if p is not None])
    centre, half = (every.max(0) + every.min(0)) / 2, (every.max(0) - every.min(0)).max() / 2 * 1.05
    length = 0.3 * half
    limits = (centre - half, centre + half)
    fig = plt.figure(figsize=(12, 12))
    for r, pose in enumerate(("zero", "fist")):
        for c, view in enumerate(_views(config.hand)):
            ax = fig.add_subplot(2, 2, 2 * r + c + 1, projection="3d")
            title = titles[pose] if c == 0 else pose.replace("zero", "zero pose")
            _panel(ax, p_robot[pose], skeleton.edges, tips, p_human[pose], up, length, limits, view, title)
    handles = [
        Line2D([], [], color=ROBOT, lw=2, label=f"robot links ({config.urdf.name})"),
        Line2D([], [], color=TIP, marker="X", ls="", label="robot points that follow fingertips"),
        Line2D([], [], color=HUMAN, lw=1.5, label=f"human hand × β = {beta:g} (parametric, 0.18 m)"),
        Line2D([], [], color="k", lw=2, label=f"robot {config.wrist_link} axes x, y, z (red, green, blue)"),
        Line2D([], [], color="k", lw=1, ls="--", label="human wrist axes as R_robot_human_rpy maps them"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    n = len(report.findings)
    fig.suptitle(f"handretarget check-config: {config.name} — {n} warning{'' if n == 1 else 's'}", fontsize=12)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.07, top=0.93, wspace=0.05, hspace=0.15)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
