"""How the Cartesian objective's orientation weight and streaming smoothness shape a slow pinch.

    .venv/bin/python bench/cartesian_weights.py

The parametric hand goes from open to its pinch in 300 frames, then from open to rest in 300, streamed
through allegro_right_cartesian and allegro_right_hybrid with each pair of weights. Printed per pair and
mapper: the largest joint step between frames (rad; the first frame and the jump between the two motions
left out), the mean fingertip position error to the targets (mm) and the robot thumb–index gap at the end of
the pinch (mm; the human's is 0).
"""

from __future__ import annotations

import itertools
import json

import numpy as np

from app.human.hand_model import HumanHandModel, pinch_pose
from app.retarget.cartesian import CartesianObjective
from app.retarget.mappers import MAPPERS, load_mapper_config


def main() -> None:
    model = HumanHandModel()
    ramp = np.linspace(0.0, 1.0, 300)[:, None]
    q_h = np.concatenate([ramp * pinch_pose(model.shape.dip_coupling)[None], ramp * model.rest_pose()[None]])
    keypoints = model.keypoints(q_h)
    rows = []
    for orientation, smoothness in itertools.product([1e-4, 1e-3, 1e-2], [1e-4, 1e-3, 1e-2]):
        row = {"orientation_weight": orientation, "smoothness": smoothness}
        for kind in ("cartesian", "hybrid"):
            config = load_mapper_config(f"allegro_right_{kind}")
            objective = CartesianObjective(orientation_weight=orientation, smoothness=smoothness)
            m = MAPPERS[kind](config.model_copy(update={"objective": objective}))
            session = m.new_session()
            q = np.array([session.retarget(kp, frame="wrist").qpos for kp in keypoints])
            step = np.delete(np.abs(np.diff(q, axis=0)).max(1), [0, 299])
            _, P, _ = m.goal(m.read(keypoints, frame="wrist"))
            T = m.robot_fingertips(q)
            row[kind] = {
                "max_step_rad": round(float(step.max()), 3),
                "tip_error_mm": round(float(np.linalg.norm(T[..., :3, 3] - P, axis=-1).mean() * 1e3), 1),
                "pinch_gap_mm": round(float(np.linalg.norm(T[299, 0, :3, 3] - T[299, 1, :3, 3]) * 1e3), 1),
            }
        rows.append(row)
        print(json.dumps(row))


if __name__ == "__main__":
    main()
