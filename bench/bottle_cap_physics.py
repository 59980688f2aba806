"""The bottle-cap scene's physics check: the robot-side plan driven by the robot's own IK (no operator, no
mapping), as planned and with the pads misplaced, 40 s each.

    .venv/bin/python bench/bottle_cap_physics.py

Offsets are in the hand's base frame: +x down (toward the bottle), +y toward the index, +z toward the
fingertips; the thumb sits at −z. Prints per gait the cap's turn after 40 s and the time to 360°.
"""

from __future__ import annotations

import json

import numpy as np

from handretarget.experiments.bottle_cap import RHO_GRIP, scripted

GAITS = {
    "as planned": (None, RHO_GRIP),
    "pads 1.5 cm too low (on the neck)": ((0.015, 0.0, 0.0), RHO_GRIP),
    "pads 1 cm outside the cap at the grip": (None, 0.040),
    "pads just touching the cap (no squeeze)": (None, 0.030),
    "triangle 1.5 cm up (the cap's top rim)": ((-0.015, 0.0, 0.0), RHO_GRIP),
    "triangle 1.5 cm toward the thumb": ((0.0, 0.0, -0.015), RHO_GRIP),
    "triangle 1.5 cm toward the fingertips": ((0.0, 0.0, 0.015), RHO_GRIP),
    "triangle 1.5 cm toward the index": ((0.0, 0.015, 0.0), RHO_GRIP),
    "triangle 1.5 cm toward the ring": ((0.0, -0.015, 0.0), RHO_GRIP),
}


def main() -> None:
    for name, (offset, rho) in GAITS.items():
        tr = scripted(None if offset is None else np.array(offset), rho_grip=rho, time_limit_s=40.0)
        row = {"gait": name, "cap_deg": round(float(tr.cap_deg[-1])), "time_to_360_s": tr.time_to_target_s}
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
