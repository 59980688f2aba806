"""A hand exoskeleton as an input: fingertip poses → (calibration, finger IK) → the operator's joint angles."""
