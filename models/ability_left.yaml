# Ability Hand (left): the right config's mirror image. Its URDF (dex-urdf's, under --urdf-dir) has the right
# hand's link names; init-config on it finds the same vectors and a wrist frame rolled the other way.
name: ability_left
mirror_of: ability_right
urdf: ${urdf_dir}/ability_hand/ability_hand_left.urdf
R_robot_human_rpy: [-0.018886, -0.039503, -0.034322]
