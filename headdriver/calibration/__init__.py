"""headdriver.calibration.file."""
