"""Viewer fixtures: a viewer on a free loopback port, and the Allegro config."""

from __future__ import annotations

import pytest

from handretarget.retarget.mappers import load_mapper_config
from handretarget.viewer.viewer import Viewer


@pytest.fixture(scope="module")
def allegro():
    return load_mapper_config("allegro_right")


@pytest.fixture
def viewer():
    v = Viewer(port=0)
    yield v
    v.close()
