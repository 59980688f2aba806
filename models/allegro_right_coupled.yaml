# The Allegro Hand (right) with each finger's DIP following its PIP (<mimic> in the URDF: DIP = 0.8·PIP + 0.05
# rad, urdf/make_allegro.py): a hand with mimic joints. Only the driven joints are in joint_names; the mimic
# joints move with them in the solver, the check and the renders. Everything else is allegro_right's.
extends: allegro_right
name: allegro_right_coupled
urdf: ../urdf/allegro_hand_right_coupled.urdf
joint_names: [joint_0.0, joint_1.0, joint_2.0, joint_4.0, joint_5.0, joint_6.0, joint_8.0, joint_9.0, joint_10.0, joint_12.0, joint_13.0, joint_14.0, joint_15.0]
