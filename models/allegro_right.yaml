# Allegro Hand (right), vector retargeting. Fields and defaults: docs/configs.md.
name: allegro_right
urdf: ../urdf/allegro_hand_right.urdf
hand: right
wrist_link: wrist
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
# wrist→tip, →PIP and →DIP fix each finger's posture (a tip alone leaves a redundant joint per finger, tip + PIP
# two mirror solutions of the last two joints); s1: finger→thumb, s2: finger→finger. The smoothness and filter
# at the end are this hand's own (bench/default_sweep.py: ahead of dex-retargeting's default output on every
# metric of four inputs, docs/configs.md); allegro_right_pinch is the paper's objective, which closes a pinch.
vectors:
  - {name: wrist_thumb, links: [wrist, link_15.0_tip], human: [wrist, thumb_tip]}
  - {name: wrist_index, links: [wrist, link_3.0_tip], human: [wrist, index_tip]}
  - {name: wrist_middle, links: [wrist, link_7.0_tip], human: [wrist, middle_tip]}
  - {name: wrist_ring, links: [wrist, link_11.0_tip], human: [wrist, ring_tip]}
  - {name: wrist_thumb_mcp, links: [wrist, link_14.0], human: [wrist, thumb_mcp]}
  - {name: wrist_index_pip, links: [wrist, link_2.0], human: [wrist, index_pip]}
  - {name: wrist_middle_pip, links: [wrist, link_6.0], human: [wrist, middle_pip]}
  - {name: wrist_ring_pip, links: [wrist, link_10.0], human: [wrist, ring_pip]}
  - {name: wrist_thumb_ip, links: [wrist, link_15.0], human: [wrist, thumb_ip]}
  - {name: wrist_index_dip, links: [wrist, link_3.0], human: [wrist, index_dip]}
  - {name: wrist_middle_dip, links: [wrist, link_7.0], human: [wrist, middle_dip]}
  - {name: wrist_ring_dip, links: [wrist, link_11.0], human: [wrist, ring_dip]}
  - {name: index_thumb, links: [link_3.0_tip, link_15.0_tip], human: [index_tip, thumb_tip], group: s1}
  - {name: middle_thumb, links: [link_7.0_tip, link_15.0_tip], human: [middle_tip, thumb_tip], group: s1}
  - {name: ring_thumb, links: [link_11.0_tip, link_15.0_tip], human: [ring_tip, thumb_tip], group: s1}
  - {name: index_middle, links: [link_3.0_tip, link_7.0_tip], human: [index_tip, middle_tip], group: s2}
  - {name: index_ring, links: [link_3.0_tip, link_11.0_tip], human: [index_tip, ring_tip], group: s2}
  - {name: middle_ring, links: [link_7.0_tip, link_11.0_tip], human: [middle_tip, ring_tip], group: s2}
# Points along each finger (its PIP and DIP joints, the middles of its middle and distal phalanges, its tip),
# held apart where PyBullet finds the fingers colliding: the thumb against the middle and ring fingers, and
# neighbouring fingers; not the thumb against the index (its pinch partner), nor thumb tip against fingertip.
keep_apart:
  distance: 0.036
  points:
    thumb: ["link_14.0@0,0,0.026", link_15.0, "link_15.0@0,0,0.027", link_15.0_tip]
    index: [link_2.0, "link_2.0@0,0,0.019", link_3.0, "link_3.0@0,0,0.019", link_3.0_tip]
    middle: [link_6.0, "link_6.0@0,0,0.019", link_7.0, "link_7.0@0,0,0.019", link_7.0_tip]
    ring: [link_10.0, "link_10.0@0,0,0.019", link_11.0, "link_11.0@0,0,0.019", link_11.0_tip]
  pairs: [[thumb, middle], [thumb, ring], [index, middle], [middle, ring]]
  skip: [[link_15.0_tip, link_7.0_tip], [link_15.0_tip, link_11.0_tip]]
objective: {smoothness: 0.1}
filter: {beta: 0.45}
