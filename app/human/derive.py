"""Fill the parts of a HandState a mapper needs from the parts the input has.

Joint angles come from keypoints by fitting the parametric hand (``handretarget.human.fit_hand``); fingertip poses in
{B3} from keypoints and joint angles (``handretarget.human.tip_poses``), fitting the angles first when the input has
only keypoints (a camera). A part that cannot be derived stays missing, and ``HandState.require`` names it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from handretarget.human.fit_hand import fit_joint_angles
from handretarget.human.state import HandState, Part
from handretarget.human.tip_poses import tip_poses


def complete(state: HandState, needs: Iterable[Part]) -> HandState:
    """``state`` with what ``needs`` asks for and ``state`` lacks, where it can be derived."""
    needs = set(needs)
    keypoints, angles = state.p_wrist_keypoints, state.joint_angles
    if keypoints is None:
        return state
    tips = state.T_aux_tips
    want_tips = tips is None and "fingertip_poses" in needs
    if angles is None and ("joint_angles" in needs or want_tips):
        angles = fit_joint_angles(keypoints, state.side)
    if want_tips and angles is not None:  # want_tips fitted the angles above
        tips = tip_poses(keypoints, angles, state.side)
    if angles is state.joint_angles and tips is state.T_aux_tips:
        return state
    return replace(state, joint_angles=angles, T_aux_tips=tips)
