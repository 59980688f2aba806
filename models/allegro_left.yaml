# Allegro Hand (left), vision-retargeting objective.
# Every objective default and its reason: app/objective/params.py. Solver: app/solver/params.py.
name: allegro_left
urdf: ../urdf/allegro_hand_left.urdf
hand: left
wrist_link: wrist
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
# The human wrist frame (x palm normal, z wrist→middle MCP) and the Allegro's `wrist` link agree.
R_robot_human_rpy: [0.0, 0.0, 0.0]
# In this URDF the finger chain 8–11 sits beside the thumb (the thumb is mirrored to −y, the other
# chains are not), so the human index drives link_11.0_tip and the human ring drives link_3.0_tip.
# wrist→tip, wrist→PIP and wrist→DIP vectors fix each finger's posture: a tip alone leaves a redundant
# joint per finger, and tip + PIP still leave two mirror solutions of the last two joints, between which a
# frame-by-frame solve flips (on the shared recording: 170 jumps > 0.5 rad with tip + PIP, 42 with DIP too).
# s1: finger→thumb; s2: finger→finger.
vectors:
  - {name: wrist_thumb, links: [wrist, link_15.0_tip], human: [0, 4]}
  - {name: wrist_index, links: [wrist, link_11.0_tip], human: [0, 8]}
  - {name: wrist_middle, links: [wrist, link_7.0_tip], human: [0, 12]}
  - {name: wrist_ring, links: [wrist, link_3.0_tip], human: [0, 16]}
  - {name: wrist_thumb_mcp, links: [wrist, link_14.0], human: [0, 2]}
  - {name: wrist_index_pip, links: [wrist, link_10.0], human: [0, 6]}
  - {name: wrist_middle_pip, links: [wrist, link_6.0], human: [0, 10]}
  - {name: wrist_ring_pip, links: [wrist, link_2.0], human: [0, 14]}
  - {name: wrist_thumb_ip, links: [wrist, link_15.0], human: [0, 3]}
  - {name: wrist_index_dip, links: [wrist, link_11.0], human: [0, 7]}
  - {name: wrist_middle_dip, links: [wrist, link_7.0], human: [0, 11]}
  - {name: wrist_ring_dip, links: [wrist, link_3.0], human: [0, 15]}
  - {name: index_thumb, links: [link_11.0_tip, link_15.0_tip], human: [8, 4], group: s1}
  - {name: middle_thumb, links: [link_7.0_tip, link_15.0_tip], human: [12, 4], group: s1}
  - {name: ring_thumb, links: [link_3.0_tip, link_15.0_tip], human: [16, 4], group: s1}
  - {name: index_middle, links: [link_11.0_tip, link_7.0_tip], human: [8, 12], group: s2}
  - {name: index_ring, links: [link_11.0_tip, link_3.0_tip], human: [8, 16], group: s2}
  - {name: middle_ring, links: [link_7.0_tip, link_3.0_tip], human: [12, 16], group: s2}
# keep_apart: pairs of points held at least `distance` apart by w·max(0, distance − ‖p_a − p_b‖)² (w 100,
# the default: 300 and 1000 gave 21 and 19 frames and left 1–7 % of cold batch frames unconverged in 60
# iterations): the objective's stand-in for collisions between fingers. Points along each finger: its PIP and
# DIP joints, the middles of its middle and distal phalanges (`link@x,y,z`: a point in a link's frame) and its
# tip; the thumb's proximal middle, IP joint, distal middle and tip. Pairs: the thumb against the middle and
# ring fingers, and neighbouring fingers (the pairs PyBullet found colliding on the shared recording); not a
# thumb tip against a fingertip, nor the thumb against the index (its pinch partner). A pair is off while the
# human pinches those two fingers together (its S1 or S2 vector active). 3.6 cm between link axes: on the
# shared recording (a throwaway sweep streaming it, PyBullet on the reference meshes) 2.4 / 2.8 / 3.6 / 4.2 /
# 4.8 cm left 57 / 50 / 19 / 21 / 22 of 621 frames colliding at w 1000 (no pairs: 59; 3.6 cm at w 100: 19), every pinch kept, wrist→tip
# error 43.6 ± 0.2 mm throughout: the links' meshes are wider than points on their axes suggest.
# Left hand: the link_8–11 chain is the index finger's place, link_0–3 the ring's (see vectors).
keep_apart:
  - {links: ["link_14.0@0,0,0.026", link_6.0], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", link_7.0], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", link_7.0_tip], distance: 0.036}
  - {links: [link_15.0, link_6.0], distance: 0.036}
  - {links: [link_15.0, "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0, link_7.0], distance: 0.036}
  - {links: [link_15.0, "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0, link_7.0_tip], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_6.0], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_7.0], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_7.0_tip], distance: 0.036}
  - {links: [link_15.0_tip, link_6.0], distance: 0.036}
  - {links: [link_15.0_tip, "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0_tip, link_7.0], distance: 0.036}
  - {links: [link_15.0_tip, "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", link_2.0], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", link_3.0], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_14.0@0,0,0.026", link_3.0_tip], distance: 0.036}
  - {links: [link_15.0, link_2.0], distance: 0.036}
  - {links: [link_15.0, "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0, link_3.0], distance: 0.036}
  - {links: [link_15.0, "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0, link_3.0_tip], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_2.0], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_3.0], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_15.0@0,0,0.027", link_3.0_tip], distance: 0.036}
  - {links: [link_15.0_tip, link_2.0], distance: 0.036}
  - {links: [link_15.0_tip, "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: [link_15.0_tip, link_3.0], distance: 0.036}
  - {links: [link_15.0_tip, "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: [link_10.0, link_6.0], distance: 0.036}
  - {links: [link_10.0, "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: [link_10.0, link_7.0], distance: 0.036}
  - {links: [link_10.0, "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: [link_10.0, link_7.0_tip], distance: 0.036}
  - {links: ["link_10.0@0,0,0.019", link_6.0], distance: 0.036}
  - {links: ["link_10.0@0,0,0.019", "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_10.0@0,0,0.019", link_7.0], distance: 0.036}
  - {links: ["link_10.0@0,0,0.019", "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_10.0@0,0,0.019", link_7.0_tip], distance: 0.036}
  - {links: [link_11.0, link_6.0], distance: 0.036}
  - {links: [link_11.0, "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: [link_11.0, link_7.0], distance: 0.036}
  - {links: [link_11.0, "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: [link_11.0, link_7.0_tip], distance: 0.036}
  - {links: ["link_11.0@0,0,0.019", link_6.0], distance: 0.036}
  - {links: ["link_11.0@0,0,0.019", "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_11.0@0,0,0.019", link_7.0], distance: 0.036}
  - {links: ["link_11.0@0,0,0.019", "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_11.0@0,0,0.019", link_7.0_tip], distance: 0.036}
  - {links: [link_11.0_tip, link_6.0], distance: 0.036}
  - {links: [link_11.0_tip, "link_6.0@0,0,0.019"], distance: 0.036}
  - {links: [link_11.0_tip, link_7.0], distance: 0.036}
  - {links: [link_11.0_tip, "link_7.0@0,0,0.019"], distance: 0.036}
  - {links: [link_11.0_tip, link_7.0_tip], distance: 0.036}
  - {links: [link_6.0, link_2.0], distance: 0.036}
  - {links: [link_6.0, "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: [link_6.0, link_3.0], distance: 0.036}
  - {links: [link_6.0, "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: [link_6.0, link_3.0_tip], distance: 0.036}
  - {links: ["link_6.0@0,0,0.019", link_2.0], distance: 0.036}
  - {links: ["link_6.0@0,0,0.019", "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_6.0@0,0,0.019", link_3.0], distance: 0.036}
  - {links: ["link_6.0@0,0,0.019", "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_6.0@0,0,0.019", link_3.0_tip], distance: 0.036}
  - {links: [link_7.0, link_2.0], distance: 0.036}
  - {links: [link_7.0, "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: [link_7.0, link_3.0], distance: 0.036}
  - {links: [link_7.0, "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: [link_7.0, link_3.0_tip], distance: 0.036}
  - {links: ["link_7.0@0,0,0.019", link_2.0], distance: 0.036}
  - {links: ["link_7.0@0,0,0.019", "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_7.0@0,0,0.019", link_3.0], distance: 0.036}
  - {links: ["link_7.0@0,0,0.019", "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: ["link_7.0@0,0,0.019", link_3.0_tip], distance: 0.036}
  - {links: [link_7.0_tip, link_2.0], distance: 0.036}
  - {links: [link_7.0_tip, "link_2.0@0,0,0.019"], distance: 0.036}
  - {links: [link_7.0_tip, link_3.0], distance: 0.036}
  - {links: [link_7.0_tip, "link_3.0@0,0,0.019"], distance: 0.036}
  - {links: [link_7.0_tip, link_3.0_tip], distance: 0.036}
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
