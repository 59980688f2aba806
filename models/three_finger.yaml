# Three-finger hand (space teleoperation), driven by the five-to-three mapper: thumb → finger 1, index and
# middle → finger 2, ring and little → finger 3, closed-form IK per finger. Geometry (D-H lengths, limits,
# finger bases): app/robot/three_finger.py, from which urdf/make_three_finger.py writes the URDF.
name: three_finger
mapper: five_to_three
urdf: ../urdf/three_finger_hand.urdf
hand: right
joint_names: [finger1_joint1, finger1_joint2, finger1_joint3, finger2_joint1, finger2_joint2, finger2_joint3, finger3_joint1, finger3_joint2, finger3_joint3]
# scale: null measures each group's human finger length on every frame (k = L_R / L_H)
filter:
  kind: none
sim:
  max_force: 2.0  # N·m, the URDF's joint effort (urdf/make_three_finger.py)
grasp:  # the teleop scenes' grasp check (app/sim/grasp_check.py): F = −k_p·d − k_d·v per contact
  k_p: 2000.0  # N/m
  k_d: 20.0  # N·s/m
  max_force_residual: 0.5  # N: stable below |ΣF + F_ext|
  max_moment_residual: 0.02  # N·m: and below |Σr×F + M_ext|
