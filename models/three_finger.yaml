# Three-finger hand (space teleoperation), driven by the five-to-three mapper: thumb → finger 1, index and
# middle → finger 2, ring and little → finger 3, closed-form IK per finger. Geometry (D-H lengths, limits,
# finger bases): app/robot/three_finger.py, from which urdf/make_three_finger.py writes the URDF. Fields and
# defaults (the grasp check's gains and thresholds, the scale): docs/configs.md.
name: three_finger
mapper: five_to_three
urdf: ../urdf/three_finger_hand.urdf
sim:
  max_force: 2.0  # N·m, the URDF's joint effort (urdf/make_three_finger.py)
