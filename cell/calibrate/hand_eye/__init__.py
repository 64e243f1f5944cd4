"""cell.calibrate.hand_eye."""
