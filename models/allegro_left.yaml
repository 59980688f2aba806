# Allegro Hand (left): the right config's mirror image. In this URDF the finger chain 8–11 sits beside the
# thumb (the thumb is mirrored to −y, the other chains are not), so the human index drives chain 8–11 and the
# human ring chain 0–3.
name: allegro_left
mirror_of: allegro_right
urdf: ../urdf/allegro_hand_left.urdf
swap_links: [[link_0.0, link_8.0], [link_1.0, link_9.0], [link_2.0, link_10.0], [link_3.0, link_11.0], [link_3.0_tip, link_11.0_tip]]
