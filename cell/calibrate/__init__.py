"""cell.calibrate."""
