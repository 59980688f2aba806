# Allegro Hand (right), hybrid joint–Cartesian (app/retarget/hybrid.py): the fingertip targets of
# allegro_right_joint's posture while thumb and index are apart (a power grasp), allegro_right_cartesian's
# while they are close (fingertip work), blended in between (docs/configs.md).
name: allegro_right_hybrid
extends: [allegro_right_cartesian, allegro_right_joint]
mapper: hybrid
blend: {r_in: 0.03, r_out: 0.06, joint_when: apart}
