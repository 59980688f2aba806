"""The reconstruction experiment: on a few seeded operators, arc fitting beats the manual baseline on every
flexion joint, and the error grows with the noise."""

import numpy as np

from handretarget.experiments.reconstruction import JOINTS, Condition, rms_deg, run


def test_arc_fitting_beats_the_manual_baseline_on_every_flexion_joint() -> None:
    errors = run(4, Condition(frames=100))
    arc, manual = rms_deg(errors["arc"]), rms_deg(errors["manual"])
    flexion = [j for j, name in enumerate(JOINTS) if not name.endswith("abd")]
    print({JOINTS[j]: (round(arc[j], 2), round(manual[j], 2)) for j in range(len(JOINTS))})
    assert (arc[flexion] < manual[flexion]).all()
    assert np.isfinite(errors["arc"]).all()


def test_less_noise_less_error() -> None:
    quiet, loud = (rms_deg(run(3, Condition(noise_mm=n, noise_deg=n, frames=100))["arc"]).mean() for n in (0.1, 1.0))
    assert quiet < loud
