# LEAP Hand (left): the right config's mirror image. urdf/leap_hand_left.urdf reflects each of the right hand's
# link frames in its own x, so a point on a finger's centre line keeps its coordinates, the palm's points are
# symmetric about the mirror plane, and the same joint angles give the mirrored posture: nothing to swap.
name: leap_left
mirror_of: leap_right
urdf: ../urdf/leap_hand_left.urdf
