"""A config whose robot wrist frame disagrees with the human one is loaded with a warning, not silently."""

from __future__ import annotations

import logging

from handretarget.retarget.mappers import load_mapper, load_mapper_config
from handretarget.retarget.vector import Retargeter
from tests.conftest import shipped_configs


def test_a_palm_turned_away_from_the_human_wrist_frame_warns(caplog) -> None:
    turned = load_mapper_config("allegro_right").model_copy(update={"R_robot_human_rpy": (1.5707963, 0.0, 0.0)})
    with caplog.at_level(logging.WARNING, logger="handretarget.retarget.vector"):
        Retargeter(turned)
    assert "wrist→middle-tip vector is 90° from the human wrist frame" in caplog.text


def test_the_shipped_configs_load_without_a_frame_warning(caplog) -> None:
    with caplog.at_level(logging.WARNING, logger="handretarget.retarget.vector"):
        for name in shipped_configs():
            load_mapper(name)
    assert "from the human wrist frame" not in caplog.text
