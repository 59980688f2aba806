"""The robots the service can drive: one mapper per config in ``models/`` (the vector ``Retargeter`` or the
five-to-three mapper, as the config's ``mapper`` says), built on first use.

Only config names are accepted, never paths: a request must not make the server read a file of its choosing.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np

from handretarget.config import available_configs
from handretarget.errors import UnknownRobot
from handretarget.retarget.mappers import Mapper, load_mapper
from handretarget.server.schemas import EXAMPLE_HAND

Loader = Callable[[str], Mapper]


class RobotRegistry:
    """Thread-safe: routes run in a thread pool, and two first requests for a robot must build it once."""

    def __init__(self, names: list[str] | None = None, loader: Loader = load_mapper):
        self._names = sorted(available_configs() if names is None else names)
        self._loader = loader
        self._built: dict[str, Mapper] = {}
        self._lock = threading.Lock()

    def names(self) -> list[str]:
        return list(self._names)

    def check(self, name: str) -> str:
        """The name, or UnknownRobot listing the known ones (cheap: builds nothing)."""
        if name not in self._names:
            raise UnknownRobot(f"robot: unknown config {name!r}; known: {self._names}")
        return name

    def get(self, name: str) -> Mapper:
        self.check(name)
        with self._lock:
            if name not in self._built:
                self._built[name] = self._loader(name)
            return self._built[name]

    def warm_up(self, name: str) -> None:
        """Build the robot and solve once, so the first request does not pay for loading the kernels (a
        mapper that needs more than keypoints is only built)."""
        mapper = self.get(name)
        if mapper.needs <= {"keypoints"}:
            mapper.new_session().retarget(np.asarray(EXAMPLE_HAND), frame="wrist")
