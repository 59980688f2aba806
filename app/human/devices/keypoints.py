"""Keypoints: 21 points in MediaPipe order, metres, from a hand tracker (a camera's landmarks, an XR
headset's hand joints mapped to MediaPipe's order)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictFloat

from handretarget.human.devices.base import Device, Reading


class KeypointsReading(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    keypoints: list[list[StrictFloat]] = Field(description="(21, 3) metres, MediaPipe order.")
    frame: Literal["world", "wrist"] = Field("world", description="world: any frame; wrist: the human wrist frame.")


class Keypoints(Device):
    kind = "keypoints"
    Fields = KeypointsReading

    def reading(self, fields: KeypointsReading) -> Reading:
        p = np.asarray(fields.keypoints, dtype=np.float64)  # the mapper checks shape and finiteness
        return Reading(p, fields.frame, "keypoints", p, fields.frame)
