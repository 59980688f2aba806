"""How a trial loads a mapping: calibrated to the operator where the mapper declares it takes a calibration."""

from __future__ import annotations

import pytest

from handretarget.errors import InvalidInput
from handretarget.experiments import mappings
from handretarget.experiments.exo_operator import ExoOperator
from handretarget.retarget.capabilities import Calibratable


def test_a_trial_calibrates_the_mappings_that_take_a_calibration() -> None:
    op = ExoOperator(0)
    for name in ("cartesian", "hybrid"):
        model_hand, operators = mappings.load(name), mappings.load(name, op)
        assert isinstance(operators, Calibratable)
        assert operators.scale != pytest.approx(model_hand.scale, rel=1e-3)  # this operator's hand, not the model's
    joint = mappings.load("joint", op)
    assert not isinstance(joint, Calibratable) and joint.config == mappings.load("joint").config


def test_an_unknown_mapping_is_refused_by_name() -> None:
    with pytest.raises(InvalidInput, match=r"mapping: 'glove' is not one of \['joint', 'cartesian', 'hybrid'"):
        mappings.load("glove")
