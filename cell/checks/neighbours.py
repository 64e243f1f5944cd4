"""How far neighbouring measurements are apart before ICP: the cell's believed head poses over a
grid of overlapping spots against the truth (virtual cell; scoring only).
"""

from __future__ import annotations

import numpy as np

from cell.backends import Referee
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.devices.bundle import CellDevices
from cell.pose.chain import T_flange_head_of, chain_T_room_head
from cell.pose.positioning import Station, face_spot, spot_on_section
from cell.pose.stations import head_field
from planning.footprint import footprint

GRID = (3, 3)
"""Neighbouring spots across and up the section."""
OVERLAP = 0.3
"""Fraction of the field that neighbours share."""
SAMPLE_MM = 4.0
"""Spacing of the wall points the overlap is sampled at."""


def neighbour_spots(station: Station) -> list[tuple[float, float]]:
    """Section (u, v) mm of the GRID spots round the section's centre, row by row."""
    width, height = station.section.size_mm
    field = head_field()
    step = [(1.0 - OVERLAP) * f for f in (field.width_mm, field.height_mm)]
    return [
        (
            width / 2 + (i - (GRID[0] - 1) / 2) * step[0],
            height / 2 + (j - (GRID[1] - 1) / 2) * step[1],
        )
        for j in range(GRID[1])
        for i in range(GRID[0])
    ]


def _overlap_points(station: Station, T_a: np.ndarray, T_b: np.ndarray) -> np.ndarray:
    """(m, 3) room points of the wall plane inside both heads' fields (true poses)."""
    width, height = station.section.size_mm
    u, v = np.meshgrid(np.arange(0.0, width, SAMPLE_MM), np.arange(0.0, height, SAMPLE_MM))
    wall = station.wall
    points = (
        spot_on_section(station, 0.0, 0.0)
        + u.reshape(-1, 1) * wall.u_axis
        + v.reshape(-1, 1) * wall.v_axis
    )
    return points[footprint(points, T_a, head_field()) & footprint(points, T_b, head_field())]


def misalignment_mm(
    station: Station, believed: list[np.ndarray], true: list[np.ndarray]
) -> list[float]:
    """RMS distance (mm) between where each pair of grid neighbours puts their shared wall
    points.

    A wall point ``p`` measured by neighbours i and j lands at ``E_i p`` and ``E_j p``
    (``E = T_room_head_believed @ inv(T_room_head_true)``); the RMS of their distance over the
    overlap is the pre-ICP misalignment ICP must take out. The platform and lift errors are
    common to both neighbours and cancel; what is left is the arm's absolute error between the
    two poses and the hand-eye error seen from two directions."""
    pairs = [(k, k + 1) for k in range(len(true)) if (k + 1) % GRID[0]] + [
        (k, k + GRID[0]) for k in range(len(true) - GRID[0])
    ]
    out = []
    for a, b in pairs:
        points = _overlap_points(station, true[a], true[b])
        if not len(points):
            continue
        E_a, E_b = (believed[k] @ np.linalg.inv(true[k]) for k in (a, b))
        moved = [points @ E[:3, :3].T + E[:3, 3] for E in (E_a, E_b)]
        out.append(float(np.sqrt(np.mean(np.sum((moved[0] - moved[1]) ** 2, axis=1)))))
    return out


def run_pose_chain_check(
    devices: CellDevices, referee: Referee, station: Station, hand_eye: HandEyeCalibration | None
) -> dict:
    """The pre-ICP misalignment of the GRID's neighbours (the cell set up at ``station``) with
    ``hand_eye``, and for comparison from the same reported poses with the nominal design and
    with the true head pose on the flange (what is left is the arm's own error).

    The arm takes the head to the GRID's spots at one platform position and lift height,
    overlapping by OVERLAP (as the planner's automatic poses will), every pose checked; each
    spot's ``T_room_head`` from the pose record's chain is compared with the truth."""
    links, true = [], []
    for u, v in neighbour_spots(station):
        face_spot(devices, station, u, v, T_flange_head=T_flange_head_of(hand_eye))
        position = devices.platform.position()
        assert position is not None  # face_spot stands at the station's confirmed position
        links.append(
            (
                position.T_room_platform,
                devices.lift.height_mm(),
                devices.arm.reported_pose(),
            )
        )
        true.append(referee.true_T_room_head())

    def rms(T_flange_head: np.ndarray) -> list[float]:
        believed = [chain_T_room_head(*link, T_flange_head) for link in links]
        return misalignment_mm(station, believed, true)

    pairs = rms(T_flange_head_of(hand_eye))
    figures = {
        "pre_icp_misalignment_rms_mm": float(np.sqrt(np.mean(np.square(pairs)))),
        "pre_icp_misalignment_max_pair_mm": max(pairs),
        "pre_icp_misalignment_nominal_hand_eye_rms_mm": float(
            np.sqrt(np.mean(np.square(rms(T_flange_head_of(None)))))
        ),
        "pre_icp_misalignment_true_hand_eye_rms_mm": float(
            np.sqrt(np.mean(np.square(rms(referee.true_T_flange_head()))))
        ),
    }
    return {
        **{k: round(v, 4) for k, v in figures.items()},
        "neighbour_pairs": len(pairs),
        "measurements": len(true),
        "hand_eye_calibration_id": None if hand_eye is None else hand_eye.id,
    }
