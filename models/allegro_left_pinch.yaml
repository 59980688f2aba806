# The Allegro Hand (left) with the paper's objective: allegro_left as allegro_right_pinch is allegro_right.
extends: allegro_left
name: allegro_left_pinch
objective: {tip_weight: 1.0, pair_weight: 1.0, w_s1: 200.0, w_s2: 400.0, smoothness: 0.03}
filter: {kind: none}
