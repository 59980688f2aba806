# LEAP Hand (right), vector retargeting. Fields and defaults: docs/configs.md.
# Joint names are the numbers 0-15 (quoted); in each finger the palm joint is the second name ("1" palm ->
# mcp_joint, then "0" side to side, "2", "3"). The root link `base` is the wrist: fingers along z, thumb toward
# y, palm toward x, as the human wrist frame, so R_robot_human_rpy is the default.
name: leap_right
urdf: ../urdf/leap_hand_right.urdf
hand: right
wrist_link: base
joint_names: ["0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "10", "11", "12", "13", "14", "15"]
# A relaxed start: each flexion a fifth of the way to its upper limit (handretarget init-config's).
q_rest: [0.0, 0.446, 0.377, 0.4084, 0.0, 0.446, 0.377, 0.4084, 0.0, 0.446, 0.377, 0.4084, 0.4188, 0.4886, 0.38, 0.376]
# beta: the straight middle finger's base -> tip (0.228 m) over the parametric hand's wrist -> tip (0.18 m).
# The paper's objective, unfiltered, which closes a human pinch: the code defaults press this hand's fingers
# into each other (self-collision frames of the recording 408 against 135; docs/benchmarks.md, LEAP Hand).
objective: {beta: 1.27, s_max: 1.27, tip_weight: 1.0, pair_weight: 1.0, w_s1: 200.0, w_s2: 400.0, smoothness: 0.03}
filter: {kind: none}
solver: {max_iters: 100}  # a cold LEAP solve takes more steps than the Allegro's to meet the tolerances
sim: {max_force: 0.95}  # N·m, the URDF's joint effort
# Link frames sit on the joint axes at one side of each finger; the points named here lie on those axes at the
# finger's centre line (z = 0.015 in a finger's links, -0.015 in the thumb's), where the tip frames are.
# Wrist -> tip fixes the fingertips; the phalanx vectors (MCP -> PIP -> DIP -> tip, the thumb's CMC -> MCP ->
# IP -> tip) the posture: the LEAP's palm is short for its fingers (base -> knuckle 0.09 m, knuckle -> tip
# 0.14 m; a human's are about equal), so wrist -> PIP and wrist -> DIP vectors, as on the Allegro, would ask
# for straight knuckles and curled tips.
vectors:
  - {name: wrist_thumb, links: [base, thumb_tip_head], human: [wrist, thumb_tip]}
  - {name: wrist_index, links: [base, index_tip_head], human: [wrist, index_tip]}
  - {name: wrist_middle, links: [base, middle_tip_head], human: [wrist, middle_tip]}
  - {name: wrist_ring, links: [base, ring_tip_head], human: [wrist, ring_tip]}
  - {name: index_mcp_pip, links: ["mcp_joint@0,0,0.0154", "dip@0,0,0.015"], human: [index_mcp, index_pip]}
  - {name: index_pip_dip, links: ["dip@0,0,0.015", "fingertip@0,0,0.015"], human: [index_pip, index_dip]}
  - {name: index_dip_tip, links: ["fingertip@0,0,0.015", index_tip_head], human: [index_dip, index_tip]}
  - {name: middle_mcp_pip, links: ["mcp_joint_2@0,0,0.0154", "dip_2@0,0,0.015"], human: [middle_mcp, middle_pip]}
  - {name: middle_pip_dip, links: ["dip_2@0,0,0.015", "fingertip_2@0,0,0.015"], human: [middle_pip, middle_dip]}
  - {name: middle_dip_tip, links: ["fingertip_2@0,0,0.015", middle_tip_head], human: [middle_dip, middle_tip]}
  - {name: ring_mcp_pip, links: ["mcp_joint_3@0,0,0.0154", "dip_3@0,0,0.015"], human: [ring_mcp, ring_pip]}
  - {name: ring_pip_dip, links: ["dip_3@0,0,0.015", "fingertip_3@0,0,0.015"], human: [ring_pip, ring_dip]}
  - {name: ring_dip_tip, links: ["fingertip_3@0,0,0.015", ring_tip_head], human: [ring_dip, ring_tip]}
  - {name: thumb_cmc_mcp, links: [thumb_pip, "thumb_dip@0,0,-0.015"], human: [thumb_cmc, thumb_mcp]}
  - {name: thumb_mcp_ip, links: ["thumb_dip@0,0,-0.015", "thumb_fingertip@0,0,-0.015"], human: [thumb_mcp, thumb_ip]}
  - {name: thumb_ip_tip, links: ["thumb_fingertip@0,0,-0.015", thumb_tip_head], human: [thumb_ip, thumb_tip]}
  - {name: index_thumb, links: [index_tip_head, thumb_tip_head], human: [index_tip, thumb_tip], group: s1}
  - {name: middle_thumb, links: [middle_tip_head, thumb_tip_head], human: [middle_tip, thumb_tip], group: s1}
  - {name: ring_thumb, links: [ring_tip_head, thumb_tip_head], human: [ring_tip, thumb_tip], group: s1}
  - {name: index_middle, links: [index_tip_head, middle_tip_head], human: [index_tip, middle_tip], group: s2}
  - {name: index_ring, links: [index_tip_head, ring_tip_head], human: [index_tip, ring_tip], group: s2}
  - {name: middle_ring, links: [middle_tip_head, ring_tip_head], human: [middle_tip, ring_tip], group: s2}
# Points along each finger's centre line (PIP and DIP joints, the middles of the middle and distal phalanges,
# the tip), held apart where PyBullet finds the fingers colliding: neighbouring fingers, the thumb against each
# finger (off while they pinch; never tip against tip), the fingertips against the palm under them, the thumb
# against the palm's edge. 0.04 m: the LEAP's links are 26-34 mm across. The palm's points are in the base
# frame and symmetric about its x-z plane (the left hand's mirror plane), so leap_left inherits them as they are.
keep_apart:
  distance: 0.04
  points:
    thumb: ["thumb_dip@0,0.023,-0.015", "thumb_fingertip@0,0,-0.015", "thumb_fingertip@0,-0.03,-0.015", thumb_tip_head]
    index: ["dip@0,0,0.015", "dip@0,-0.018,0.015", "fingertip@0,0,0.015", "fingertip@0,-0.024,0.015", index_tip_head]
    middle: ["dip_2@0,0,0.015", "dip_2@0,-0.018,0.015", "fingertip_2@0,0,0.015", "fingertip_2@0,-0.024,0.015", middle_tip_head]
    ring: ["dip_3@0,0,0.015", "dip_3@0,-0.018,0.015", "fingertip_3@0,0,0.015", "fingertip_3@0,-0.024,0.015", ring_tip_head]
    palm_edge: ["base@0.02,0.052,0.055", "base@0.02,-0.052,0.055", "base@0.02,0.052,0.075", "base@0.02,-0.052,0.075"]
    palm: ["base@0.005,0.045,0.05", "base@0.005,0,0.05", "base@0.005,-0.045,0.05",
           "base@0.005,0.045,0.07", "base@0.005,0,0.07", "base@0.005,-0.045,0.07"]
  pairs: [[thumb, index], [thumb, middle], [thumb, ring], [index, middle], [middle, ring], [thumb, palm_edge],
          [index, palm], [middle, palm], [ring, palm]]
  skip: [[thumb_tip_head, index_tip_head], [thumb_tip_head, middle_tip_head], [thumb_tip_head, ring_tip_head]]
