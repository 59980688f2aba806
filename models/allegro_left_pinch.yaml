# The Allegro Hand (left) with the paper's objective: allegro_left as allegro_right_pinch is allegro_right.
extends: allegro_left
name: allegro_left_pinch
objective: {}
filter: {}
