"""`cell calibrate head`: calibrate the head from views of the ChArUco board. Only images are used:
the board's corners in each camera, and their projector coordinates from the decoded stripes.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace
from typing import cast

import cv2
import numpy as np

from cell.calibrate.artefacts import CharucoSpec
from cell.calibrate.views import head_looking_at, target_frame, view_plan
from cell.devices.bundle import CellDevices
from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.positioning import Station, move_head, set_up
from cell.progress import ProgressLine
from cell.site.model import Site
from headdriver.calibration.board_points import (
    CornerSet,
    dense_samples,
    detect_corners,
    grey_image,
    projector_corners,
)
from headdriver.calibration.file import HeadCalibration
from headdriver.calibration.solve import BoardView, calibrate_head
from headdriver.capture_io import RawCapture
from headdriver.decoding.decode import DecodeSettings, _camera_info, decode_pixels, frame_images
from headdriver.patterns import sequence_from_list
from headdriver.sequence_layout import layout_of
from planning.safety import PoseRejected

logger = logging.getLogger("scancell.cell")
CALIBRATION_SETTINGS = MeasurementSettings(
    exposures_ms=(50.0, 200.0), axes=("x", "y"), colour_lights=()
)
WHITE_EXPOSURE_INDEX = 0
DENSE_SAMPLES = 200
"""Decoded board pixels per camera and view for the dense refinement."""


def white_image(capture: RawCapture, camera: str) -> np.ndarray:
    """``camera``'s frame with the projector white at the first exposure of ``capture``."""
    frames = sequence_from_list(capture.metadata["sequence"])
    white = next(i for i, f in enumerate(frames) if f.kind == "white")
    exposure = capture.metadata["exposures_ms"][WHITE_EXPOSURE_INDEX]
    record = next(
        r
        for r in capture.select(camera=camera, kind="fringe", exposure_ms=exposure)
        if r.pattern_index == white
    )
    return capture.image(record.file)


def board_view(
    capture: RawCapture,
    board: cv2.aruco.CharucoBoard,
    projector_size: tuple[int, int],
    *,
    seed: int = 0,
) -> BoardView:
    """Corners in each camera and in the projector, and dense decoded board pixels, from one
    calibration capture."""
    frames = sequence_from_list(capture.metadata["sequence"])
    settings = DecodeSettings()
    rng = np.random.default_rng(seed)
    cameras, projected, dense = [], [], []
    for record in capture.metadata["cameras"]:
        info = _camera_info(capture, record["name"])
        corners = detect_corners(
            grey_image(
                white_image(capture, record["name"]),
                bayer_pattern=info.bayer_pattern,
                black_level=info.black_level_dn,
            ),
            board,
        )
        images = frame_images(capture, record["name"], len(frames))
        maps = [
            decode_pixels(images, layout_of(frames, axis), info, settings, length).position
            for axis, length in (("x", projector_size[0]), ("y", projector_size[1]))
        ]
        radius = max(4, round(20 * info.width / 3376))
        cameras.append(corners)
        projected.append(projector_corners(corners, maps[0], maps[1], radius_px=radius))
        dense.append(dense_samples(corners, maps[0], maps[1], count=DENSE_SAMPLES, rng=rng))
    pair = tuple[CornerSet, CornerSet]  # the head's two cameras
    return BoardView(cast(pair, tuple(cameras)), cast(pair, tuple(projected)), tuple(dense))


def calibrate_head_job(
    devices: CellDevices,
    site: Site,
    *,
    section: str,
    views: int = 12,
    place_board: Callable[[np.ndarray], None] | None = None,
    spec: CharucoSpec = CharucoSpec(),
) -> HeadCalibration:
    """Take the views and solve. ``place_board(T_room_board)`` puts the board up (the virtual
    cell places it; on hardware the operator mounts it there).

    The arm takes the head through :func:`cell.calibrate.views.view_plan` (each pose checked
    like any other); at each, both cameras see the board lit white and under stripes along x
    and y."""
    station = Station.first_of(site, section)
    set_up(devices, station)
    T_room_board = target_frame(station, spec.size_mm)
    if place_board is not None:
        place_board(T_room_board)
    centre = np.array([spec.size_mm[0] / 2, spec.size_mm[1] / 2, 0.0])
    board, observed = spec.board(), []
    progress = ProgressLine("calibrate head")
    for k, view in enumerate(view_plan(views)):
        try:
            move_head(
                devices,
                station,
                head_looking_at(T_room_board, centre, view),
                label=f"board view {k + 1}",
            )
        except PoseRejected as refusal:
            logger.warning("board view %d skipped: %s", k + 1, refusal)
            continue
        observed.append(
            board_view(
                acquire(devices, CALIBRATION_SETTINGS), board, devices.projector.resolution, seed=k
            )
        )
        progress(k + 1, views, f"board view, {sum(len(c) for c in observed[-1].camera)} corners")
    sizes = tuple((c.info.width, c.info.height) for c in devices.cameras)
    calibration = calibrate_head(observed, board, sizes, devices.projector.resolution)
    return replace(
        calibration, camera_serials=tuple(camera.info.serial for camera in devices.cameras)
    )
