"""The mappings the exoskeleton experiments (tapping, bottle cap) compare, and how a trial loads one.

``hybrid`` is the shipped config, joint mapping while thumb and index are apart (the bottle task's reading);
``hybrid_close`` the same config the other way round (the paper's eq. (9) as printed: joint mapping while they
are close), so both directions are measured on both tasks.
"""

from __future__ import annotations

from handretarget.errors import InvalidInput
from handretarget.experiments.exo_operator import ExoOperator
from handretarget.retarget.base import Mapper
from handretarget.retarget.capabilities import Calibratable
from handretarget.retarget.mappers import load_mapper_config, mapper_for

# mapping → (config, top-level fields replaced)
MAPPINGS: dict[str, tuple[str, dict]] = {
    "joint": ("allegro_right_joint", {}),
    "cartesian": ("allegro_right_cartesian", {}),
    "hybrid": ("allegro_right_hybrid", {}),
    "hybrid_close": ("allegro_right_hybrid", {"blend": {"r_in": 0.03, "r_out": 0.06, "joint_when": "close"}}),
}


def load(mapping: str, op: ExoOperator | None = None) -> Mapper:
    """The mapping's mapper, calibrated to ``op``'s flat hand where it takes a calibration."""
    if mapping not in MAPPINGS:
        raise InvalidInput(f"mapping: {mapping!r} is not one of {list(MAPPINGS)}")
    name, overrides = MAPPINGS[mapping]
    config = load_mapper_config(name, **overrides)
    mapper = mapper_for(config)
    if op is not None and isinstance(mapper, Calibratable):
        return mapper.calibrated(op.calibration_state())
    return mapper
