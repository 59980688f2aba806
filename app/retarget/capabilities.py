"""What a mapper may offer beyond ``Mapper``, each a small protocol it implements: a caller asks the type
(``isinstance(mapper, Calibratable)``), never the attribute. What a config may carry for the simulated hand
(a wrist frame to render from, a grasp section) is asked the same way (``handretarget.sim.capabilities``)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from handretarget.human.state import HandState
from handretarget.retarget.base import Mapper


@runtime_checkable
class Calibratable(Protocol):
    """Fits itself to one operator from a frame of them holding its calibration pose (Cartesian, hybrid)."""

    def calibrated(self, state: HandState) -> Mapper:
        """This mapper fitted to the operator of ``state``, one frame of the calibration pose."""
        ...


@runtime_checkable
class Blended(Protocol):
    """Blends two mappings by a weight per frame (hybrid: 1 follows the joint mapping, 0 the Cartesian one)."""

    def blend(self, state: HandState) -> np.ndarray:
        """k (T,) for the frames of ``state``."""
        ...
