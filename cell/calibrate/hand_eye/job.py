"""`cell calibrate hand-eye`: the head's pose on the flange, from views of the ChArUco board. Only
images and reported poses are used; a refused pose is tried less tilted, then skipped, and reported.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import cv2
import numpy as np

from cell.calibrate.artefacts import CharucoSpec
from cell.calibrate.hand_eye.board import HandEyeView, HeadOptics
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.calibrate.hand_eye.poses import DEFAULT_POSES, hand_eye_plan
from cell.calibrate.hand_eye.solve import solve_hand_eye
from cell.calibrate.head import white_image
from cell.calibrate.views import head_looking_at, target_frame
from cell.devices.bundle import CellDevices
from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.positioning import Station, move_head, set_up
from cell.progress import ProgressLine
from cell.site.model import Site
from headdriver.calibration.board_points import CornerSet, detect_corners, grey_image
from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import RawCapture
from headdriver.decoding.decode import _camera_info
from planning.safety import PoseRejected

logger = logging.getLogger("scancell.cell")
BOARD_SETTINGS = MeasurementSettings(exposures_ms=(50.0,), axes=(), colour_lights=())
"""One exposure of the projector's white and black frames, no stripes, no colour."""
TILT_FALLBACK = (1.0, 0.8, 0.6)
"""Fractions of a planned pose's tilt tried in turn when the pose is refused (reach, clearance)."""


def board_corners(capture: RawCapture, board: cv2.aruco.CharucoBoard) -> tuple[CornerSet, ...]:
    """The board's corners in each camera's white frame of ``capture``."""
    found = []
    for record in capture.metadata["cameras"]:
        info = _camera_info(capture, record["name"])
        found.append(
            detect_corners(
                grey_image(
                    white_image(capture, record["name"]),
                    bayer_pattern=info.bayer_pattern,
                    black_level=info.black_level_dn,
                ),
                board,
            )
        )
    return tuple(found)


def head_optics(head: HeadCalibration, devices: CellDevices) -> HeadOptics:
    """The head calibration's cameras at the resolution of ``devices``' cameras."""
    head.check_cameras(tuple(camera.info.serial for camera in devices.cameras))
    return HeadOptics(
        tuple(
            head.for_sensor(c, camera.info.width, camera.info.height)
            for c, camera in enumerate(devices.cameras)
        ),
        tuple(head.T_head_cams),
    )


def _move_to_view(
    devices: CellDevices,
    station: Station,
    T_room_board: np.ndarray,
    centre: np.ndarray,
    view: tuple[float, float, float, float],
    label: str,
) -> float:
    """Move to ``view`` or, where its pose is refused, to the same direction less tilted;
    the tilt factor used (PoseRejected if even the least tilted is refused)."""
    for factor in TILT_FALLBACK:
        tilted = (view[0] * factor, view[1] * factor, view[2], view[3])
        try:
            move_head(devices, station, head_looking_at(T_room_board, centre, tilted), label=label)
            return factor
        except PoseRejected as refusal:
            if factor == TILT_FALLBACK[-1]:
                raise
            logger.info("%s refused (%s); trying it less tilted", label, refusal)
    raise AssertionError("TILT_FALLBACK is empty")


def take_board_views(
    devices: CellDevices, station: Station, T_room_board: np.ndarray, spec: CharucoSpec, poses: int
) -> tuple[list[HandEyeView], list[str]]:
    """The views of the plan the arm could take, and a line for each pose taken less tilted
    or refused."""
    centre = np.array([spec.size_mm[0] / 2, spec.size_mm[1] / 2, 0.0])
    board, views, notes = spec.board(), [], []
    progress = ProgressLine("calibrate hand-eye")
    for k, view in enumerate(hand_eye_plan(poses)):
        try:
            factor = _move_to_view(
                devices, station, T_room_board, centre, view, f"hand-eye pose {k + 1}"
            )
        except PoseRejected as refusal:
            logger.warning("hand-eye pose %d skipped: %s", k + 1, refusal)
            notes.append(f"pose {k + 1} refused: {refusal}")
            continue
        if factor != 1.0:
            notes.append(
                f"pose {k + 1} taken at {100 * factor:.0f}% of its tilt (the planned one was "
                f"refused)"
            )
        views.append(
            HandEyeView(
                devices.arm.reported_pose(), board_corners(acquire(devices, BOARD_SETTINGS), board)
            )
        )
        progress(
            k + 1,
            poses,
            f"pose {k + 1}, {' + '.join(str(len(c)) for c in views[-1].corners)} corners",
        )
    return views, notes


def calibrate_hand_eye_job(
    devices: CellDevices,
    site: Site,
    head: HeadCalibration,
    *,
    section: str,
    poses: int = DEFAULT_POSES,
    place_board: Callable[[np.ndarray], None] | None = None,
    spec: CharucoSpec = CharucoSpec(),
) -> HandEyeCalibration:
    """Take the views and solve. ``place_board(T_room_board)`` puts the board up (the virtual
    cell places it; on hardware the operator mounts it there and it must not move until the
    last pose).

    The board stands in front of the section (as for the head calibration); the arm takes the
    head through :func:`cell.calibrate.hand_eye.poses.hand_eye_plan`, every pose checked for
    reach, joint limits and clearance. At each, both cameras take one image with the projector
    white; the board's corners found in them are paired with the arm's reported
    ``T_base_flange``, and :func:`cell.calibrate.hand_eye.solve.solve_hand_eye` does the rest."""
    station = Station.first_of(site, section)
    set_up(devices, station)
    T_room_board = target_frame(station, spec.size_mm)
    if place_board is not None:
        place_board(T_room_board)
    views, notes = take_board_views(devices, station, T_room_board, spec, poses)
    solution = solve_hand_eye(views, head_optics(head, devices), spec.board())
    report = {**solution.report, "poses_planned": poses, "pose_notes": notes}
    return HandEyeCalibration.new(solution.T_flange_head, head.id, solution.T_base_board, report)
