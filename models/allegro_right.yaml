# Allegro Hand (right), vision-retargeting objective.
# Every objective default and its reason: app/objective/params.py. Solver: app/solver/params.py.
name: allegro_right
urdf: ../urdf/allegro_hand_right.urdf
hand: right
wrist_link: wrist
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
# The human wrist frame (x palm normal, z wrist→middle MCP) and the Allegro's `wrist` link agree.
R_robot_human_rpy: [0.0, 0.0, 0.0]
# wrist→tip, wrist→PIP and wrist→DIP vectors fix each finger's posture: a tip alone leaves a redundant
# joint per finger, and tip + PIP still leave two mirror solutions of the last two joints, between which a
# frame-by-frame solve flips (on the shared recording: 170 jumps > 0.5 rad with tip + PIP, 42 with DIP too).
# s1: finger→thumb; s2: finger→finger.
vectors:
  - {name: wrist_thumb, links: [wrist, link_15.0_tip], human: [0, 4]}
  - {name: wrist_index, links: [wrist, link_3.0_tip], human: [0, 8]}
  - {name: wrist_middle, links: [wrist, link_7.0_tip], human: [0, 12]}
  - {name: wrist_ring, links: [wrist, link_11.0_tip], human: [0, 16]}
  - {name: wrist_thumb_mcp, links: [wrist, link_14.0], human: [0, 2]}
  - {name: wrist_index_pip, links: [wrist, link_2.0], human: [0, 6]}
  - {name: wrist_middle_pip, links: [wrist, link_6.0], human: [0, 10]}
  - {name: wrist_ring_pip, links: [wrist, link_10.0], human: [0, 14]}
  - {name: wrist_thumb_ip, links: [wrist, link_15.0], human: [0, 3]}
  - {name: wrist_index_dip, links: [wrist, link_3.0], human: [0, 7]}
  - {name: wrist_middle_dip, links: [wrist, link_7.0], human: [0, 11]}
  - {name: wrist_ring_dip, links: [wrist, link_11.0], human: [0, 15]}
  - {name: index_thumb, links: [link_3.0_tip, link_15.0_tip], human: [8, 4], group: s1}
  - {name: middle_thumb, links: [link_7.0_tip, link_15.0_tip], human: [12, 4], group: s1}
  - {name: ring_thumb, links: [link_11.0_tip, link_15.0_tip], human: [16, 4], group: s1}
  - {name: index_middle, links: [link_3.0_tip, link_7.0_tip], human: [8, 12], group: s2}
  - {name: index_ring, links: [link_3.0_tip, link_11.0_tip], human: [8, 16], group: s2}
  - {name: middle_ring, links: [link_7.0_tip, link_11.0_tip], human: [12, 16], group: s2}
objective:
  beta: 1.6
  epsilon: 0.03
  eta: 0.03
  s_min: 0.05
  s_max: 1.6
  k: 300.0
  c: 0.02
  lam: 0.001
  gamma: 1.0e-5
  w_default: 1.0
  w_s1: 200.0
  w_s2: 400.0
  smoothness: 0.03
solver:
  max_iters: 60
  max_iters_stream: 50
  n_starts: 1
filter:
  kind: none
