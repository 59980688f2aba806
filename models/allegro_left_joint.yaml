# Allegro Hand (left) driven joint by joint: as allegro_right_joint, with two differences the left URDF
# makes, so it is written out rather than mirrored: its chain 8–11 sits beside the thumb (the human index
# drives it, the human ring chain 0–3, as in allegro_left), and a finger's first joint turns it away from
# the thumb (sign -1 on the abductions).
name: allegro_left_joint
mapper: joint
urdf: ../urdf/allegro_hand_left.urdf
hand: left
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
joints:
  - {robot: joint_8.0, human: index_abd, sign: -1}
  - {robot: joint_9.0, human: index_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_10.0, human: index_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_11.0, human: index_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_4.0, human: middle_abd, sign: -1}
  - {robot: joint_5.0, human: middle_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_6.0, human: middle_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_7.0, human: middle_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_0.0, human: ring_abd, sign: -1}
  - {robot: joint_1.0, human: ring_mcp, robot_range: [0.0, 1.61]}
  - {robot: joint_2.0, human: ring_pip, robot_range: [0.0, 1.709]}
  - {robot: joint_3.0, human: ring_dip, robot_range: [0.0, 1.618]}
  - {robot: joint_12.0, human: thumb_cmc_flex}
  - {robot: joint_13.0, human: thumb_cmc_abd}
  - {robot: joint_14.0, human: thumb_mcp}
  - {robot: joint_15.0, human: thumb_ip}
