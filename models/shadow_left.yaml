# Shadow Hand (left): the right config's mirror image. Its URDF (dex-urdf's, under --urdf-dir) has the right
# hand's link names and frames; init-config on it writes the right config's every value.
name: shadow_left
mirror_of: shadow_right
urdf: ${urdf_dir}/shadow_hand/shadow_hand_left.urdf
