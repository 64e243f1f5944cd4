"""Head calibration: board observations, the solve and its bundle adjustment, the calibration
file, and the fits of the VDI/VDE 2634-2 artefacts."""
