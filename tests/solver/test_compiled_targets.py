"""The compiled one-frame targets equal ``build_targets``: every field, on frames that pinch and frames that
do not, with keep-apart rows on and off."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.objective.targets import build_targets
from handretarget.solver.compiled_targets import TargetBuilder


@pytest.mark.parametrize("name", ["allegro_right", "leap_right", "allegro_left"])
def test_frame_targets_equal_build_targets(load_retargeter, synthetic_sequences, name):
    r = load_retargeter(name)
    vectors = r.objective.vectors.numpy()
    params = r.objective.params
    builder = TargetBuilder(vectors, params)
    rng = np.random.default_rng(0)
    frames = np.concatenate([synthetic_sequences[k] for k in ("pinch", "open_close", "wave")])
    if name.endswith("left"):
        frames = frames * [1.0, -1.0, 1.0]  # a left hand: the right one mirrored across the wrist's xz plane
    pinching = 0
    for p in frames[rng.choice(len(frames), 60, replace=False)]:
        q_ref = rng.normal(size=(1, len(r.joint_names)))
        want = build_targets(p[None], vectors, params, q_ref)
        got = builder.build(p[None], q_ref)
        for field in ("target", "weight", "angle_weight", "direction", "human_distance"):
            np.testing.assert_allclose(getattr(got, field), getattr(want, field), rtol=1e-12, atol=1e-14,
                                       err_msg=field)  # fmt: skip
        for field in ("s1_active", "s2_active"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field), err_msg=field)
        assert got.q_ref is q_ref
        pinching += bool(want.s1_active.any())
    assert 0 < pinching < 60  # both kinds of frame were compared
    batch = frames[:50]
    q_ref = rng.normal(size=(50, len(r.joint_names)))
    want, got = build_targets(batch, vectors, params, q_ref), builder.build(batch, q_ref)
    np.testing.assert_allclose(got.target, want.target, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(got.weight, want.weight, rtol=1e-12, atol=1e-14)

