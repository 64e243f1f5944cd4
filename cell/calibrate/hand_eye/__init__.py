"""Hand-eye calibration: the head's pose on the flange (``T_flange_head``) from the arm's reported
poses and the head's views of a fixed ChArUco board."""
