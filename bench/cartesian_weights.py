"""How the Cartesian objective's orientation weight and streaming smoothness shape a slow pinch.

    .venv/bin/python bench/cartesian_weights.py

Two motions of the parametric hand, each its own stream: from open to its pinch in 300 frames, and from open
to rest in 300; and the shared recording streamed, through allegro_right_cartesian and allegro_right_hybrid
with each pair of weights. Printed per pair and mapper: the largest joint step between frames of the two
motions (rad; first frames left out), the mean fingertip position error to the targets (mm), the robot
thumb–index gap at the end of the pinch (mm; the human's is 0), and the recording's jitter (mean |Δ²q|, rad).
"""

from __future__ import annotations

import itertools
import json

import numpy as np

from handretarget.human.hand_model import HumanHandModel, pinch_pose
from handretarget.retarget.cartesian import CartesianObjective
from handretarget.retarget.mappers import MAPPERS, load_mapper_config

RECORDING = "../shared/fixtures/human_hand_right_wrist_frame.npz"


def main() -> None:
    model = HumanHandModel()
    ramp = np.linspace(0.0, 1.0, 300)[:, None]
    motions = [model.keypoints(ramp * pose[None]) for pose in (pinch_pose(model.shape.dip_coupling), model.rest_pose())]
    recording = np.load(RECORDING)["keypoints"]
    rows = []
    for orientation, smoothness in itertools.product([1e-4, 1e-3, 1e-2], [1e-4, 1e-3, 1e-2]):
        row = {"orientation_weight": orientation, "smoothness": smoothness}
        for kind in ("cartesian", "hybrid"):
            config = load_mapper_config(f"allegro_right_{kind}")
            objective = CartesianObjective(orientation_weight=orientation, smoothness=smoothness)
            m = MAPPERS[kind](config.model_copy(update={"objective": objective}))
            steps, errors = [], []
            for keypoints in motions:
                session = m.new_session()
                q = np.array([session.retarget(kp, frame="wrist").qpos for kp in keypoints])
                steps.append(np.abs(np.diff(q, axis=0))[1:].max())
                _, P, _ = m.goal(m.read(keypoints, frame="wrist"))
                T = m.robot_fingertips(q)
                errors.append(np.linalg.norm(T[..., :3, 3] - P, axis=-1).mean())
                if len(steps) == 1:
                    gap = np.linalg.norm(T[-1, 0, :3, 3] - T[-1, 1, :3, 3])
            q_rec = m.retarget_batch(recording, frame="wrist", sequence=True).qpos
            row[kind] = {
                "max_step_rad": round(float(max(steps)), 3),
                "tip_error_mm": round(float(np.mean(errors) * 1e3), 1),
                "pinch_gap_mm": round(float(gap * 1e3), 1),
                "recording_jitter_rad": round(float(np.abs(np.diff(q_rec, 2, axis=0)).mean()), 4),
            }
        rows.append(row)
        print(json.dumps(row))


if __name__ == "__main__":
    main()
