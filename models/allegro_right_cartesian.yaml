# Allegro Hand (right) following the operator's fingertip poses (exoskeleton, glove, camera) through the
# middle finger's base frame {B3} (app/retarget/cartesian.py; fields and the chain: docs/configs.md).
# The Allegro's finger links have the parametric hand's axes (z along the finger, x toward the palm), so the
# human fingertip frame (x distal, z nail) is Ry(-90°) in each tip link. Its first finger joint turns a
# straight finger about its own axis, so a fingertip's sideways place comes from the flexion joints.
name: allegro_right_cartesian
mapper: cartesian
urdf: ../urdf/allegro_hand_right.urdf
hand: right
wrist_link: wrist
aux_link: link_4.0
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_3.0, joint_4.0, joint_5.0, joint_6.0, joint_7.0, joint_8.0, joint_9.0, joint_10.0, joint_11.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
fingers:
  - {human: thumb, tip: link_15.0_tip, tip_rpy: [0.0, -1.5707963267948966, 0.0]}
  - {human: index, tip: link_3.0_tip, tip_rpy: [0.0, -1.5707963267948966, 0.0]}
  - {human: middle, tip: link_7.0_tip, tip_rpy: [0.0, -1.5707963267948966, 0.0]}
  - {human: ring, tip: link_11.0_tip, tip_rpy: [0.0, -1.5707963267948966, 0.0]}
# Flexion joints kept out of hyperextension (their URDF lower limits are below 0): a fingertip target nearer
# than the straight finger reaches is then met by curling forward, not by a zig-zag through the MCP and DIP.
ik_ranges:
  joint_1.0: [0.0, 1.61]
  joint_2.0: [0.0, 1.709]
  joint_3.0: [0.0, 1.618]
  joint_5.0: [0.0, 1.61]
  joint_6.0: [0.0, 1.709]
  joint_7.0: [0.0, 1.618]
  joint_9.0: [0.0, 1.61]
  joint_10.0: [0.0, 1.709]
  joint_11.0: [0.0, 1.618]
  joint_14.0: [0.0, 1.644]
  joint_15.0: [0.0, 1.719]
