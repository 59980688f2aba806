# The LEAP Hand (right) with the paper's objective (its weights, no output filter): a human pinch (thumb–finger
# under 3 cm) pulls the robot's pinch closed. leap_right, with the defaults that beat dex-retargeting's output,
# leaves a pinch open; this one costs wrist→tip error and jitter (docs/configs.md). Take it for pinch grasps.
extends: leap_right
name: leap_right_pinch
objective: {beta: 1.27, s_max: 1.27, tip_weight: 1.0, pair_weight: 1.0, w_s1: 200.0, w_s2: 400.0, smoothness: 0.03}
filter: {kind: none}
