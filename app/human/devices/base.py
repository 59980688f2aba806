"""What an input device is: the fields of one of its readings and how a reading becomes the hand a mapper
reads. A device is one file in this folder (``handretarget.human.devices`` finds it): a ``Device`` subclass
with its ``kind`` (its name on the wire and on the command line), its ``Fields`` (a pydantic model: the
bounds of one reading, checked once for every route) and ``reading``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from handretarget.errors import InvalidInput
from handretarget.human.state import HandState, InputKind

Side = Literal["right", "left"]


class DeviceOptions(BaseModel):
    """What the devices are read with, where a reading alone does not say (the service's settings, the
    command line's options)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    glove: str = Field("cyberglove_18", description="The glove calibration, models/gloves/<name>.yaml.")


class Reading(NamedTuple):
    """One reading as a mapper takes it, and as a recording keeps it."""

    hand: HandState | np.ndarray  # a one-frame HandState, or keypoints (21, 3) in ``frame``
    frame: Literal["world", "wrist"]  # the keypoints' frame (a HandState is in the wrist frame)
    given: InputKind  # what the device measured: the recording keeps it as given
    values: np.ndarray  # float64, that part as given: keypoints (21, 3), joint angles (20,), ...
    given_frame: str | None = None  # keypoints: world | wrist


class Device(ABC):
    """One device of one hand (``side``); ``read`` is called once per reading, in order."""

    kind: ClassVar[str]
    Fields: ClassVar[type[BaseModel]]

    def __init__(self, side: Side, options: DeviceOptions | None = None):
        self.side, self.options = side, options or DeviceOptions()

    @classmethod
    def check(cls, data: Mapping[str, Any] | BaseModel) -> BaseModel:
        """One reading as sent (a mapping of ``Fields``' fields) → its ``Fields``; InvalidInput naming the field.
        Cheap: a route checks a reading with it before queueing the reading."""
        if isinstance(data, cls.Fields):
            return data
        try:
            return cls.Fields.model_validate(data)
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"]) or "reading"
            raise InvalidInput(f"{cls.kind} reading: {where}: {first['msg']} ({exc.error_count()} problem(s); "
                               f"fields: {sorted(cls.Fields.model_fields)})") from None  # fmt: skip

    def read(self, data: Mapping[str, Any] | BaseModel) -> Reading:
        """One reading, as sent or checked → the hand; InvalidInput naming the field."""
        return self.reading(self.check(data))

    @abstractmethod
    def reading(self, fields: Any) -> Reading:
        """A validated reading → the hand."""

    def close(self) -> None:  # noqa: B027 (most devices hold nothing: not abstract)
        """Release what the device holds (a connection, a tracker); the stream that opened it calls this."""
