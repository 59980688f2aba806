"""Recording fixtures: a store in a temporary directory, a header, and frames of every kind with random
values (fixed seed), so a round trip has something to get wrong."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.record import FrameRecord, HumanInput, RecordingMeta, RecordingStore, SolverStatus, config_json

JOINTS = [f"joint_{i}.0" for i in range(16)]


@pytest.fixture
def store(tmp_path) -> RecordingStore:
    return RecordingStore(tmp_path / "recordings")


@pytest.fixture
def meta() -> RecordingMeta:
    config = config_json({"name": "allegro_right", "beta": 1.27})
    return RecordingMeta(robot="allegro_right", joint_names=JOINTS, config=config, operator="ada",
                         calibration="ada-0123456789abcdef", source="test")  # fmt: skip


def make_frames(seed: int = 0) -> list[FrameRecord]:
    """One of each: a camera frame with a hand, one without, keypoints in each frame, joint angles, fingertip
    poses, a frame with a check result; awkward floats (subnormal, -0.0, 1e300) included."""
    rng = np.random.default_rng(seed)
    odd = np.array([5e-324, -0.0, 1e300, -1e-300, np.pi])

    def q() -> np.ndarray:
        x = rng.normal(size=16)
        x[:5] = odd
        return x

    def solver() -> SolverStatus:
        return SolverStatus(converged=bool(rng.integers(2)), cost=float(rng.random()), iterations=int(rng.integers(50)),
                            ms=float(rng.random() * 5))  # fmt: skip

    jpeg = b"\xff\xd8\xff\xe0" + rng.bytes(5000) + b"\xff\xd9"
    return [
        FrameRecord(timestamp=1000.0, t=0.5, client_seq=7, image=jpeg, image_size=(1280, 720),
                    human=HumanInput(kind="keypoints", values=rng.normal(size=(21, 3)), frame="world"), qpos=q(),
                    solver=solver()),
        FrameRecord(timestamp=1000.1, t=0.6, client_seq=8, image=b"\xff\xd8\x00\xff\xd9", image_size=(64, 48),
                    reason="no hand detected"),
        FrameRecord(timestamp=1000.2, client_seq=-(2**63), human=HumanInput(kind="keypoints",
                    values=rng.normal(size=(21, 3)), frame="wrist"), qpos=q(), solver=solver()),
        FrameRecord(timestamp=1000.3, t=1e9, image_size=(640, 480), human=HumanInput(kind="keypoints",
                    values=rng.random(size=(21, 3)), frame="image"), qpos=q(),
                    solver=SolverStatus(converged=False, cost=None, iterations=0, ms=0.25)),
        FrameRecord(timestamp=1000.4, human=HumanInput(kind="joint_angles", values=rng.normal(size=20)), qpos=q(),
                    solver=solver(), check={"collisions": [["link_a", "link_b", 0.001]], "limit_margin": -0.01}),
        FrameRecord(timestamp=1000.5, t=2.0, client_seq=2**63 - 1, human=HumanInput(kind="exo_poses",
                    values=rng.normal(size=(3, 4, 4)), frame="world"), qpos=q(), solver=solver()),
    ]  # fmt: skip


@pytest.fixture
def frames() -> list[FrameRecord]:
    return make_frames()
