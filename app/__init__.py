"""handretarget: human hand keypoints → robot hand joint commands."""

from app.errors import ConfigError, InvalidInput, MissingInput, RetargetError, UnknownRobot
from app.human.state import HandState
from app.retarget.base import BatchResult, Mapper, RetargetResult, Session
from app.retarget.mappers import load_mapper
from app.retarget.vector import Retargeter

__all__ = [
    "BatchResult",
    "ConfigError",
    "HandState",
    "InvalidInput",
    "Mapper",
    "MissingInput",
    "RetargetError",
    "RetargetResult",
    "Retargeter",
    "Session",
    "UnknownRobot",
    "load_mapper",
]
