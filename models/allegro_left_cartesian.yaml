# Allegro Hand (left), Cartesian: the right config's mirror image, with allegro_left's chain swap (the human
# index drives chain 8–11, beside the thumb in this URDF).
name: allegro_left_cartesian
mirror_of: allegro_right_cartesian
urdf: ../urdf/allegro_hand_left.urdf
swap_links: [[link_3.0_tip, link_11.0_tip]]
