"""Joining stations: a second platform position that stood 18 mm and 0.4 deg off where it was
believed (the platform's error: centimetres) is found by FPFH + RANSAC and refined by the ICP
stages to within 0.01 mm over the overlap."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from alignment.join import join_stations
from alignment.sequence import moved
from relief import relief, rms_error_mm


def test_a_station_centimetres_off_is_joined() -> None:
    first, second = relief(0.0, 250.0, seed=1), relief(150.0, 420.0, seed=2)
    T_off = np.eye(4)
    T_off[:3, :3] = Rotation.from_euler("y", 0.4, degrees=True).as_matrix()
    T_off[:3, 3] = [15.0, -6.0, 9.0]
    anchor, joined = join_stations([first, moved(second, T_off)])
    overlap = second.points[second.points[:, 0] < 250.0]
    assert anchor is None and not joined.flagged
    assert rms_error_mm(np.eye(4), T_off, overlap) > 15.0 and rms_error_mm(joined.T_target_source, T_off, overlap) <= 0.01
