"""A data glove: raw sensor counts, read through its calibration (``models/gloves/``) into the parametric
hand's joint angles and the keypoints they give (``handretarget.human.glove``)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, StrictFloat

from handretarget.human.devices.base import Device, DeviceOptions, Reading, Side
from handretarget.human.glove import N_SENSORS, GloveCalibration
from handretarget.human.glove import Glove as GloveModel
from handretarget.human.hand_model import HandShape, HumanHandModel


class GloveReading(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    values: list[StrictFloat] = Field(
        min_length=N_SENSORS, max_length=N_SENSORS, description="The glove's raw sensor counts, in SENSORS order."
    )


class Glove(Device):
    kind = "glove"
    Fields = GloveReading

    def __init__(self, side: Side, options: DeviceOptions | None = None):
        super().__init__(side, options)
        self.glove = GloveModel(GloveCalibration.load(self.options.glove), HumanHandModel(HandShape(side=side)))

    def reading(self, fields: GloveReading) -> Reading:
        state = self.glove.state(fields.values)  # InvalidInput for a wrong count or a non-finite value
        return Reading(state, "wrist", "joint_angles", state.array("joint_angles")[0])
