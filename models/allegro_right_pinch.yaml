# The Allegro Hand (right) with the paper's objective (its weights, no output filter): a
# human pinch (thumb–finger under 3 cm) pulls the robot's pinch closed. allegro_right, tuned against
# dex-retargeting's default output, leaves a pinch open; this one costs wrist→tip error and jitter
# (docs/configs.md). Take it for pinch grasps.
extends: allegro_right
name: allegro_right_pinch
objective: {tip_weight: 1.0, pair_weight: 1.0, w_s1: 200.0, w_s2: 400.0, smoothness: 0.03}
filter: {kind: none}
