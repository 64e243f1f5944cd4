"""The pose chain from room to head (docs/design.md "Pose chain and hand-eye calibration"), and head
targets turned into flange targets. Only what the cell knows is used: the entered platform
position, the reported lift height and arm pose, the hand-eye calibration. Millimetres.
"""

from __future__ import annotations

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.design import NOMINAL_CELL, CellDesign
from cell.site.model import Site
from headdriver.head_design import NOMINAL_HEAD
from planning.safety import WallPlane
from planning.view_plan import facing_pose

NOMINAL_SOURCE = "nominal head design (no hand-eye calibration given)"
"""``T_flange_head_source`` of a record made without a hand-eye calibration."""


def T_flange_head_of(hand_eye: HandEyeCalibration | None) -> np.ndarray:
    """(4, 4) the calibrated head pose on the flange, or the design's where none is given."""
    return NOMINAL_HEAD.T_flange_head() if hand_eye is None else np.array(hand_eye.T_flange_head)


def chain_T_room_head(
    T_room_platform: np.ndarray,
    lift_height_mm: float,
    T_base_flange: np.ndarray,
    T_flange_head: np.ndarray,
    design: CellDesign = NOMINAL_CELL,
) -> np.ndarray:
    """(4, 4) ``T_room_head`` = T_room_platform @ T_platform_base(lift) @ T_base_flange @
    T_flange_head."""
    return (
        np.asarray(T_room_platform)
        @ design.T_platform_base(lift_height_mm)
        @ np.asarray(T_base_flange)
        @ np.asarray(T_flange_head)
    )


def chain_record(
    T_room_platform: np.ndarray,
    lift_height_mm: float,
    T_base_flange: np.ndarray,
    hand_eye: HandEyeCalibration | None,
    design: CellDesign = NOMINAL_CELL,
) -> dict:
    """The links of the chain and ``T_room_head`` (JSON-ready), with the hand-eye calibration's
    id and the head calibration whose frame it is (None: the nominal design, and the record says
    so). A measurement keeps this pose record in its capture's metadata, so that
    :func:`T_room_head_of` can rebuild ``T_room_head`` with a calibration redone later."""
    T_platform_base = design.T_platform_base(lift_height_mm)
    T_flange_head = T_flange_head_of(hand_eye)
    return {
        "T_room_platform": np.asarray(T_room_platform).tolist(),
        "lift_height_mm": float(lift_height_mm),
        "T_platform_base": T_platform_base.tolist(),
        "T_base_flange_reported": np.asarray(T_base_flange).tolist(),
        "T_flange_head": T_flange_head.tolist(),
        "hand_eye_calibration_id": None if hand_eye is None else hand_eye.id,
        "hand_eye_head_calibration_id": None if hand_eye is None else hand_eye.head_calibration_id,
        "T_flange_head_source": NOMINAL_SOURCE
        if hand_eye is None
        else f"hand-eye calibration {hand_eye.id}",
        "T_room_head": chain_T_room_head(
            T_room_platform, lift_height_mm, T_base_flange, T_flange_head, design
        ).tolist(),
    }


def T_room_head_of(
    record: dict, hand_eye: HandEyeCalibration | None = None, design: CellDesign = NOMINAL_CELL
) -> np.ndarray:
    """(4, 4) ``T_room_head`` rebuilt from a measurement's pose record: with ``hand_eye`` (a
    calibration redone since) or, if None, the record's own ``T_flange_head``."""
    T_flange_head = (
        np.asarray(record["T_flange_head"]) if hand_eye is None else hand_eye.T_flange_head
    )
    T_room_platform = np.asarray(
        record["platform"]["T_room_platform"] if "platform" in record else record["T_room_platform"]
    )
    return chain_T_room_head(
        T_room_platform,
        record["lift_height_mm"],
        record["T_base_flange_reported"],
        T_flange_head,
        design,
    )


def T_room_base(
    T_room_platform: np.ndarray, lift_height_mm: float, design: CellDesign
) -> np.ndarray:
    """(4, 4) robot base to room."""
    return T_room_platform @ design.T_platform_base(lift_height_mm)


def head_facing(
    point_room: np.ndarray, normal_room: np.ndarray, along_room: np.ndarray, *, distance_mm: float
) -> np.ndarray:
    """``T_room_head`` (4, 4) looking at ``point_room`` along ``-normal_room`` from
    ``distance_mm``, head x along ``along_room`` (:func:`planning.view_plan.facing_pose`)."""
    return facing_pose(point_room, normal_room, along_room, distance_mm=distance_mm)


def flange_target(
    T_room_head: np.ndarray, T_room_base: np.ndarray, T_flange_head: np.ndarray
) -> np.ndarray:
    """``T_base_flange`` (4, 4) that puts the head at ``T_room_head``."""
    return np.linalg.inv(T_room_base) @ T_room_head @ np.linalg.inv(T_flange_head)


def walls_in_base(site: Site, T_room_base: np.ndarray) -> list[WallPlane]:
    """Every wall of ``site`` as a plane in the base frame, with its sections' relief envelope."""
    T_base_room = np.linalg.inv(T_room_base)
    planes = []
    for wall in site.planes:
        envelope = max((s.relief_mm for s in wall.sections), default=0.0)
        point = T_base_room[:3, :3] @ wall.origin_mm + T_base_room[:3, 3]
        planes.append(WallPlane(wall.name, point, T_base_room[:3, :3] @ wall.normal, envelope))
    return planes
