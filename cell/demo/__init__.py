"""`cell demo`: the whole main job on the virtual cell, from calibration to the aligned model."""
