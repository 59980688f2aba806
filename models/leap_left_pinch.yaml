# The LEAP Hand (left) with the paper's objective: leap_left as leap_right_pinch is leap_right.
extends: leap_left
name: leap_left_pinch
objective: {beta: 1.27, s_max: 1.27, tip_weight: 1.0, pair_weight: 1.0, w_s1: 200.0, w_s2: 400.0, smoothness: 0.03}
filter: {kind: none}
