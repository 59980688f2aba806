"""The one human-hand state every input produces and every mapper consumes.

Inputs fill what they measure: a camera or keypoint stream the 21 keypoints; a glove the parametric hand's
joint angles and the keypoints they imply; an exoskeleton its fingertip poses (and the joint angles its
calibration reconstructs). A mapper names the parts it needs (``Mapper.needs``); ``handretarget.human.derive`` fills
a needed part that can be worked out from the others, and ``require`` refuses a state still lacking one.

Fingertip poses live in the auxiliary frame {B3}, the middle finger's base frame (``handretarget.human.tip_poses``):
fixed to the palm, so a mapper of fingertip positions does not depend on where the device or the wrist is.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from handretarget.errors import InvalidInput, MissingInput

Part = Literal["keypoints", "joint_angles", "fingertip_poses"]
PARTS: tuple[Part, ...] = ("keypoints", "joint_angles", "fingertip_poses")
# What an input gives as it was measured, the name a recording keeps it under: keypoints (21, 3) and joint
# angles (20,) are parts' names too; an exoskeleton's end-effector poses (3, 4, 4) in its world frame are not
# the fingertip_poses part ((T, 5, 4, 4) in {B3}), which its calibration derives from them.
InputKind = Literal["keypoints", "joint_angles", "exo_poses"]
INPUT_KINDS: tuple[InputKind, ...] = ("keypoints", "joint_angles", "exo_poses")
_FIELD = {"keypoints": "p_wrist_keypoints", "joint_angles": "joint_angles", "fingertip_poses": "T_aux_tips"}


@dataclass(frozen=True)
class HandState:
    """T frames of one hand (T = 1 for a streamed frame); every array has the frame axis first."""

    side: Literal["right", "left"]
    p_wrist_keypoints: np.ndarray | None = None  # (T, 21, 3) m, MediaPipe order, the human wrist frame
    joint_angles: np.ndarray | None = None  # (T, 20) rad, handretarget.human.hand_model.JOINT_NAMES order
    T_aux_tips: np.ndarray | None = None  # (T, 5, 4, 4) thumb..little tip poses in {B3} (human.tip_poses)
    single: bool = False  # the input was one hand, not a sequence: answers drop the frame axis

    def __post_init__(self) -> None:
        if self.p_wrist_keypoints is None and self.joint_angles is None and self.T_aux_tips is None:
            raise MissingInput("hand: the input carries none of " + ", ".join(PARTS))
        if self.side not in ("right", "left"):
            raise InvalidInput(f"hand: side {self.side!r} is not one of ['right', 'left']")
        frames = set()
        for name, trailing in (("p_wrist_keypoints", (21, 3)), ("joint_angles", (20,)), ("T_aux_tips", (5, 4, 4))):
            x = getattr(self, name)
            if x is None:
                continue
            if not isinstance(x, np.ndarray) or x.dtype != np.float64:
                try:
                    x = np.asarray(x, dtype=np.float64)
                except (TypeError, ValueError) as exc:
                    raise InvalidInput(f"hand: {name} is not numeric ({exc})") from None
                object.__setattr__(self, name, x)
            if x.ndim != 1 + len(trailing) or x.shape[1:] != trailing or len(x) == 0:
                raise InvalidInput(f"hand: {name} has shape {x.shape}; expected (T, {', '.join(map(str, trailing))})")
            if not np.isfinite(x).all():
                raise InvalidInput(f"hand: {name} holds NaN or inf")
            frames.add(len(x))
        if len(frames) > 1:
            raise InvalidInput(f"hand: its parts hold different numbers of frames {sorted(frames)}")
        if self.single and frames != {1}:
            raise InvalidInput("hand: single, but more than one frame")

    def __len__(self) -> int:
        return next(len(x) for x in (self.p_wrist_keypoints, self.joint_angles, self.T_aux_tips) if x is not None)

    def parts(self) -> tuple[Part, ...]:
        return tuple(p for p in PARTS if getattr(self, _FIELD[p]) is not None)

    def array(self, part: Part) -> np.ndarray:
        """The part's array, frame axis first; MissingInput where this state does not carry it."""
        by_part = {"keypoints": self.p_wrist_keypoints, "joint_angles": self.joint_angles,
                   "fingertip_poses": self.T_aux_tips}  # fmt: skip
        x = by_part[part]
        if x is None:
            raise MissingInput(f"hand: this input carries no {part}, only {', '.join(self.parts())}")
        return x

    def require(self, needs: Iterable[Part], who: str) -> None:
        """MissingInput naming what ``who`` needs and this input does not carry."""
        missing = [p for p in needs if getattr(self, _FIELD[p]) is None]
        if missing:
            raise MissingInput(
                f"{who} needs {', '.join(missing)}; this input carries only {', '.join(self.parts())}"
            )

    def frame(self, t: int) -> HandState:
        """Frame t as a one-frame state."""

        def pick(x):
            return None if x is None else x[t : t + 1]

        return HandState(self.side, pick(self.p_wrist_keypoints), pick(self.joint_angles), pick(self.T_aux_tips))
