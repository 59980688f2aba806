# Inspire Hand (left): the right config's mirror image. Its URDF (dex-urdf's, under --urdf-dir) has the right
# hand's link names; init-config on it finds the same vectors and a wrist frame rolled the other way.
name: inspire_left
mirror_of: inspire_right
urdf: ${urdf_dir}/inspire_hand/inspire_hand_left.urdf
R_robot_human_rpy: [-0.109769, 0.01777, -0.000248]
