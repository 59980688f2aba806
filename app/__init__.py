"""handretarget: human hand keypoints → robot hand joint commands."""

from handretarget.errors import ConfigError, InvalidInput, MissingInput, RetargetError, UnknownRobot
from handretarget.human.state import HandState
from handretarget.retarget.base import BatchResult, Mapper, RetargetResult, Session
from handretarget.retarget.mappers import load_mapper
from handretarget.retarget.vector import Retargeter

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
