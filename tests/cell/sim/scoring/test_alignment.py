"""Alignment's truth scoring with an estimated head calibration: the head frame its points
are in lies a little off the mechanical head's (a datum), and two measurements exactly in
place must score as in place once the true poses are carried to that frame."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cell.sim.scoring.alignment import head_datum, overlap_registration_errors_mm

WAVE_MM, WAVE_LENGTH_MM = 2.0, 12.0


class WavySurface:
    """z = 2 sin(x / 12) cos(y / 12) mm in the room frame, a carving's relief (viewers on the -z
    side)."""

    @staticmethod
    def height(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return WAVE_MM * np.sin(x / WAVE_LENGTH_MM) * np.cos(y / WAVE_LENGTH_MM)

    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        x, y = points[:, 0], points[:, 1]
        slope_x = WAVE_MM / WAVE_LENGTH_MM * np.cos(x / WAVE_LENGTH_MM) * np.cos(y / WAVE_LENGTH_MM)
        slope_y = (
            -WAVE_MM / WAVE_LENGTH_MM * np.sin(x / WAVE_LENGTH_MM) * np.sin(y / WAVE_LENGTH_MM)
        )
        return (self.height(x, y) - points[:, 2]) / np.sqrt(1.0 + slope_x**2 + slope_y**2)


def _T(rotvec_deg, shift_mm) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    T[:3, 3] = shift_mm
    return T


T_HEAD_CALIBRATED = _T([0.002, -0.006, 0.001], [0.012, -0.004, 0.027])
"""The calibration's head frame in the mechanical head's: a demo-sized datum (mm, deg)."""

VIEWS = [
    _T([tilt_x, tilt_y, 0.0], [x, 0.0, -300.0])
    for x, tilt_x, tilt_y in (
        (0.0, 0.0, 0.0),
        (60.0, 12.0, -10.0),
        (120.0, -10.0, 14.0),
        (180.0, 8.0, 9.0),
    )
]
"""True T_room_head of four overlapping views along the surface, tilted as the planner does."""

POINTS = 20_000
"""Points a view, as many as the scoring fits the datum on (DATUM_POINTS)."""


def _measurements(seed: int = 3) -> list[np.ndarray]:
    """Each view's points (n, 3) in the calibration's head frame: a 100 x 100 mm patch below
    it, measured with 0.01 mm of noise."""
    rng = np.random.default_rng(seed)
    out = []
    for T_room_head in VIEWS:
        x, y = rng.uniform(-50, 50, POINTS) + T_room_head[0, 3], rng.uniform(-50, 50, POINTS)
        room = np.column_stack([x, y, WavySurface.height(x, y) + rng.normal(0.0, 0.01, POINTS)])
        head = (room - T_room_head[:3, 3]) @ T_room_head[:3, :3]
        out.append((head - T_HEAD_CALIBRATED[:3, 3]) @ T_HEAD_CALIBRATED[:3, :3])
    return out


def test_the_calibrations_head_datum_is_found_from_the_true_surface() -> None:
    found = head_datum(WavySurface(), _measurements(), VIEWS)
    rotation_deg = np.degrees(
        Rotation.from_matrix(found[:3, :3] @ T_HEAD_CALIBRATED[:3, :3].T).magnitude()
    )
    print(
        f"head datum: found {np.round(found[:3, 3], 4)} mm, off by "
        f"{np.linalg.norm(found[:3, 3] - T_HEAD_CALIBRATED[:3, 3]):.5f} mm, "
        f"{rotation_deg:.5f} deg"
    )
    assert np.linalg.norm(found[:3, 3] - T_HEAD_CALIBRATED[:3, 3]) < 0.001 and rotation_deg < 0.0003


def test_measurements_in_place_score_as_in_place_once_carried_to_the_calibrations_frame() -> None:
    """Believed exactly where their points truly are (the hand-eye calibration took the datum
    up), the views score apart against the mechanical head's poses, and not against the
    calibration's."""
    points = _measurements()
    in_place = [T @ T_HEAD_CALIBRATED for T in VIEWS]
    unchanged = [np.eye(4)] * len(VIEWS)
    mechanical = overlap_registration_errors_mm(points, in_place, VIEWS, unchanged)
    datum = head_datum(WavySurface(), points, VIEWS)
    carried = overlap_registration_errors_mm(
        points, in_place, [T @ datum for T in VIEWS], unchanged
    )
    print(
        f"views in place: {np.round(mechanical, 4)} mm apart against the mechanical head, "
        f"{np.round(carried, 5)} against the calibration's"
    )
    assert len(mechanical) == 3 and min(mechanical) > 0.003 and max(carried) < 0.0005
