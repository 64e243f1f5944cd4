"""Where calibration targets go (in front of the section's centre, facing the room) and the views
the arm takes of them. Poses that fail the safety check are skipped, never forced.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from cell.pose.positioning import Station, spot_on_section
from headdriver.head_design import NOMINAL_HEAD

BOARD_STANDOFF_MM = 40.0
"""How far in front of the wall plane the calibration board stands."""


def target_frame(
    station: Station, size_mm: tuple[float, float], *, standoff_mm: float = BOARD_STANDOFF_MM
) -> np.ndarray:
    """``T_room_target`` (4, 4): a flat target (OpenCV board frame: x along the wall, y down,
    z into the target) centred in front of the section, ``standoff_mm`` from the wall."""
    wall = station.wall
    width, height = station.section.size_mm
    centre = spot_on_section(station, width / 2, height / 2) + standoff_mm * wall.normal
    x_axis, y_axis = wall.u_axis, -wall.v_axis
    T = np.eye(4)
    T[:3, :3] = np.stack([x_axis, y_axis, np.cross(x_axis, y_axis)], axis=1)
    T[:3, 3] = centre - size_mm[0] / 2 * x_axis - size_mm[1] / 2 * y_axis
    return T


def view_plan(
    count: int, *, tilt_deg: float = 28.0, seed: int = 0
) -> list[tuple[float, float, float, float]]:
    """(tilt about x, tilt about y, roll, distance factor) for ``count`` views: the frontal
    view, then a ring of tilts in both axes, rolls of up to 15 deg, distances 0.92-1.08, so that
    every parameter of the head calibration is observable."""
    rng = np.random.default_rng(seed)
    views = [(0.0, 0.0, 0.0, 1.0)]
    for k in range(count - 1):
        angle = 2 * math.pi * k / max(count - 1, 1)
        scale = tilt_deg * (0.6 + 0.4 * ((k % 3) / 2))
        views.append(
            (
                scale * math.cos(angle),
                scale * math.sin(angle),
                rng.uniform(-15, 15),
                rng.uniform(0.92, 1.08),
            )
        )
    return views


def head_looking_at(
    T_room_target: np.ndarray,
    centre_in_target: np.ndarray,
    view: tuple[float, float, float, float],
    *,
    distance_mm: float = NOMINAL_HEAD.working_distance_mm,
) -> np.ndarray:
    """``T_room_head`` looking at the target point from a tilted direction (head z towards it)."""
    tilt_x, tilt_y, roll, factor = view
    R = Rotation.from_euler("xyz", [tilt_x, tilt_y, roll], degrees=True).as_matrix()
    T_target_head = np.eye(4)
    T_target_head[:3, :3] = R
    T_target_head[:3, 3] = centre_in_target - R[:, 2] * distance_mm * factor
    return T_room_target @ T_target_head
