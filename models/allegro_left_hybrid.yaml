# Allegro Hand (left), hybrid: allegro_left_cartesian and allegro_left_joint, blended as allegro_right_hybrid.
name: allegro_left_hybrid
extends: [allegro_left_cartesian, allegro_left_joint]
mapper: hybrid
blend: {r_in: 0.03, r_out: 0.06, joint_when: apart}
