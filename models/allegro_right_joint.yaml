# Allegro Hand (right) driven joint by joint from the operator's joint angles (glove, exoskeleton): each human
# joint's range mapped linearly onto its robot joint's (app/retarget/joint.py; fields: docs/configs.md).
# Index, middle, ring ← the same human fingers (abduction, MCP, PIP, DIP), in the same order. Thumb: joint 12
# (about the palm normal, across the palm) ← CMC flexion, joint 13 (out of the palm) ← CMC abduction, then MCP,
# IP (why: docs/configs.md). The finger flexion joints map onto [0, upper]: their URDF lower limits are
# hyperextension, and a straight human finger should give a straight robot finger.
name: allegro_right_joint
mapper: joint
urdf: ../urdf/allegro_hand_right.urdf
hand: right
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
joints:
  - {robot: joint_0.0, human: index_abd}
  - {robot: joint_1.0, human: index_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_2.0, human: index_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_3.0, human: index_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_4.0, human: middle_abd}
  - {robot: joint_5.0, human: middle_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_6.0, human: middle_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_7.0, human: middle_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_8.0, human: ring_abd}
  - {robot: joint_9.0, human: ring_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_10.0, human: ring_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_11.0, human: ring_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_12.0, human: thumb_cmc_flex}
  - {robot: joint_13.0, human: thumb_cmc_abd}
  - {robot: joint_14.0, human: thumb_mcp}
  - {robot: joint_15.0, human: thumb_ip}
