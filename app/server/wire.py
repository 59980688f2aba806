"""What the service answers with a command, declared once for HTTP and the WebSocket alike.

``CommandOut`` (a command's fields) and ``FrameOut`` (an image's: the hand seen, the command or why there is
none) are the bodies of ``POST /v1/retarget``, ``/v1/hand`` and ``/v1/frames``, and the WebSocket's result
messages are the same classes with the stream's stamps added (``handretarget.server.messages``). ``command``
and ``frame`` write the library's results into them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal, TypeVar

import numpy as np
from pydantic import ConfigDict, Field

from handretarget.result import BatchResult, RetargetResult
from handretarget.server.schemas import EXAMPLE_JOINTS, EXAMPLE_QPOS
from handretarget.stream import Seen
from handretarget.vision.detector import Detection

C = TypeVar("C", bound="CommandOut")
F = TypeVar("F", bound="FrameOut")


@dataclass(frozen=True, kw_only=True)
class CommandOut:
    """Shaped like the request: (N,) and scalars for one hand, (T, N) and (T,) lists for T hands; nulls where
    there is no command."""

    __pydantic_config__ = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "robot": "allegro_right",
                    "joint_names": EXAMPLE_JOINTS,
                    "qpos": EXAMPLE_QPOS,
                    "cost": 0.0021,
                    "converged": True,
                    "iterations": 7,
                    "seq": 1,
                    "session": None,
                }
            ]
        }
    )

    robot: str
    joint_names: list[str]
    qpos: Annotated[
        list[float] | list[list[float]] | None, Field(description="rad, joint_names order, within the limits.")
    ] = None
    cost: Annotated[float | None | list[float | None], Field(description="Objective value; null where not finite.")] = (
        None
    )
    converged: bool | list[bool] | None = None
    iterations: int | list[int] | None = None
    seq: int | None = None
    session: str | None = None


@dataclass(frozen=True, kw_only=True)
class HandOut:
    handedness: Annotated[Literal["right", "left"], Field(description="The physical hand (mirroring undone).")]
    score: Annotated[float, Field(description="Detector confidence, 0..1.")]
    keypoints: Annotated[list[list[float]], Field(description="(21, 3) metres, camera axes, origin near the hand.")]
    keypoints_image: Annotated[
        list[list[float]], Field(description="(21, 3) x, y normalised to the image, z relative.")
    ]
    image_size: Annotated[list[int], Field(description="[width, height] pixels.")]


@dataclass(frozen=True, kw_only=True)
class FrameOut(CommandOut):
    """``hand: null`` and a ``reason`` when the image shows no hand. A hand that cannot be retargeted (the
    other side's hand than the robot follows, a degenerate palm) comes with null joints and a ``reason``."""

    __pydantic_config__ = ConfigDict(
        json_schema_extra={
            "examples": [
                {
                    "robot": "allegro_right",
                    "hand": None,
                    "reason": "no hand detected",
                    "joint_names": EXAMPLE_JOINTS,
                    "qpos": None,
                    "cost": None,
                    "converged": None,
                    "iterations": None,
                    "seq": 3,
                    "session": None,
                }
            ]
        }
    )

    hand: HandOut | None = None
    reason: str | None = None


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def command(
    into: type[C], robot: str, joint_names: list[str], result: RetargetResult | BatchResult | None, **more
) -> C:
    """The command (one frame's or T frames') as an ``into`` (``CommandOut`` or a message made of it), with
    ``more`` of its fields; a cost that is not finite is null."""
    names = list(joint_names)
    if result is None:
        return into(robot=robot, joint_names=names, **more)
    if isinstance(result, BatchResult):
        return into(robot=robot, joint_names=names, qpos=np.asarray(result.qpos).tolist(),
                    cost=[_finite(c) for c in result.cost], converged=[bool(c) for c in result.converged],
                    iterations=[int(i) for i in result.iterations], **more)  # fmt: skip
    return into(robot=robot, joint_names=names, qpos=np.asarray(result.qpos).tolist(), cost=_finite(result.cost),
                converged=bool(result.converged), iterations=int(result.iterations), **more)  # fmt: skip


def hand(d: Detection) -> HandOut:
    """Keypoints rounded to 6 decimals (1 µm in metres; MediaPipe's own noise is millimetres): about half the
    JSON of full float reprs, and less time to write per frame."""
    return HandOut(
        handedness=d.handedness,
        score=float(d.score),
        keypoints=np.round(d.p_world, 6).tolist(),
        keypoints_image=np.round(d.p_image, 6).tolist(),
        image_size=[int(d.image_size[0]), int(d.image_size[1])],
    )


def frame(into: type[F], robot: str, joint_names: list[str], seen: Seen, **more) -> F:
    """An image's answer as an ``into`` (``FrameOut`` or a message made of it): ``command``'s fields, the
    hand seen (null where none, or not finite) and the reason there is no command."""
    d = seen.detection
    usable = d is not None and bool(np.isfinite(d.p_world).all() and np.isfinite(d.p_image).all())
    return command(into, robot, joint_names, seen.result,
                   hand=hand(d) if usable and d is not None else None, reason=seen.reason, **more)  # fmt: skip
