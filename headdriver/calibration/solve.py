"""Calibrating the head from board views: cameras, projector (as an inverse camera) and the
cameras' poses in the projector's frame, from the images alone (:func:`calibrate_head`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np

from headdriver.calibration.board_points import CornerSet, DenseSamples
from headdriver.calibration.bundle_adjustment import DenseObservations, HeadBundle, Observations
from headdriver.calibration.file import HeadCalibration, new_calibration_id
from headdriver.camera_model import CameraModel, Distortion

logger = logging.getLogger("scancell.headdriver")
MIN_VIEWS = 6
MIN_CORNERS = 12
CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12)


class CalibrationError(RuntimeError):
    """Too few usable views or corners; the message says what to change."""


@dataclass(frozen=True)
class BoardView:
    """One board view: per camera its corners in the image and in the projector, and decoded
    board pixels with their projector coordinates (for the dense refinement)."""

    camera: tuple[CornerSet, CornerSet]
    projector: tuple[CornerSet, CornerSet]
    dense: tuple[DenseSamples, ...] = ()


def _model(K: np.ndarray, dist: np.ndarray, size: tuple[int, int]) -> CameraModel:
    d = np.asarray(dist, dtype=np.float64).ravel()
    return CameraModel(
        size[0],
        size[1],
        float(K[0, 0]),
        float(K[1, 1]),
        float(K[0, 2]),
        float(K[1, 2]),
        cast(Distortion, tuple(float(x) for x in d[:5])),
    )


def _calibrate_device(
    object_points: list[np.ndarray],
    image_points: list[np.ndarray],
    size: tuple[int, int],
    name: str,
) -> tuple[CameraModel, float]:
    if len(object_points) < MIN_VIEWS:
        raise CalibrationError(
            f"{name}: only {len(object_points)} usable views "
            f"(need {MIN_VIEWS} with at least {MIN_CORNERS} corners each); "
            "add views with the board in sight, "
            "or use more pixels (on the virtual cell: --scale 0.2 or more)"
        )
    rms, K, dist, _, _ = cv2.calibrateCamera(
        [o.astype(np.float32) for o in object_points],
        [i.astype(np.float32) for i in image_points],
        size,
        None,
        None,
        criteria=CRITERIA,
    )
    logger.info("%s: reprojection RMS %.3f px over %d views", name, rms, len(object_points))
    return _model(K, dist, size), float(rms)


def _board_points(board: cv2.aruco.CharucoBoard, corners: CornerSet) -> np.ndarray:
    return np.asarray(board.getChessboardCorners(), dtype=np.float64)[corners.ids]


def _merged_projector(view: BoardView) -> CornerSet:
    """Projector points of a view from both cameras (their mean where both decoded a corner)."""
    found: dict[int, list[np.ndarray]] = {}
    for corners in view.projector:
        for corner_id, point in zip(corners.ids, corners.points, strict=True):
            found.setdefault(int(corner_id), []).append(point)
    ids = np.array(sorted(found), dtype=int)
    return CornerSet(ids, np.array([np.mean(found[i], axis=0) for i in ids]).reshape(-1, 2))


def _common(a: CornerSet, b: CornerSet) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ids, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
    return ids, a.points[ia], b.points[ib]


def calibrate_head(
    views: list[BoardView],
    board: cv2.aruco.CharucoBoard,
    camera_sizes: tuple[tuple[int, int], ...],
    projector_size: tuple[int, int],
) -> HeadCalibration:
    """The head calibration from ``views``; report: reprojection RMS per device and pair.

    Each view gives, per camera, the board's corners in the image and, from the decoded
    fringes, the same corners in projector coordinates. Each device's intrinsics and Brown
    distortion come from OpenCV's calibrateCamera; each camera's pose from stereoCalibrate
    against the projector with those intrinsics fixed; then all of it, with every board pose,
    is refined jointly (:mod:`headdriver.calibration.bundle_adjustment`), also against decoded
    board pixels: each one's camera ray must meet the board plane where the projector put its
    decoded coordinates.
    """
    report: dict = {"views": len(views)}
    cameras = []
    for c, size in enumerate(camera_sizes):
        usable = [v.camera[c] for v in views if len(v.camera[c]) >= MIN_CORNERS]
        model, rms = _calibrate_device(
            [_board_points(board, s) for s in usable], [s.points for s in usable], size, f"cam{c}"
        )
        cameras.append(model)
        report[f"cam{c}_rms_px"] = rms
    projector_sets = [_merged_projector(v) for v in views]
    usable = [s for s in projector_sets if len(s) >= MIN_CORNERS]
    projector, rms = _calibrate_device(
        [_board_points(board, s) for s in usable],
        [s.points for s in usable],
        projector_size,
        "projector",
    )
    report["projector_rms_px"] = rms
    extrinsics = []
    for c, camera in enumerate(cameras):
        T, rms = _stereo(views, projector_sets, board, c, camera, projector)
        extrinsics.append(T)
        report[f"cam{c}_projector_stereo_rms_px"] = rms
    bundle = HeadBundle(
        cast("tuple[CameraModel, CameraModel, CameraModel]", (*cameras, projector)),
        cast("tuple[np.ndarray, np.ndarray]", tuple(extrinsics)),
        _initial_board_poses(views, board, cameras, extrinsics),
        _observations(views, projector_sets, board),
        _dense_observations(views),
    )
    (cam0, cam1, projector), T_head_cams, rms = bundle.solve()
    report["bundle_rms_px"] = rms
    logger.info(
        "joint refinement: RMS %.3f px over %d observations", rms, len(bundle.observations.device)
    )
    return HeadCalibration(new_calibration_id(), (cam0, cam1), T_head_cams, projector, report)


def _initial_board_poses(
    views: list[BoardView],
    board: cv2.aruco.CharucoBoard,
    cameras: list[CameraModel],
    extrinsics: list[np.ndarray],
) -> list[np.ndarray]:
    """``T_head_board`` of each view from the camera that saw most of the board."""
    poses = []
    for view in views:
        c = int(np.argmax([len(s) for s in view.camera]))
        corners, camera = view.camera[c], cameras[c]
        ok, rvec, tvec = cv2.solvePnP(
            _board_points(board, corners),
            corners.points,
            camera.matrix,
            np.asarray(camera.distortion),
        )
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = cv2.Rodrigues(rvec)[0], tvec.ravel()
        poses.append(extrinsics[c] @ T)
    return poses


def _observations(
    views: list[BoardView], projector_sets: list[CornerSet], board: cv2.aruco.CharucoBoard
) -> Observations:
    device, view_index, points, pixels = [], [], [], []
    for v, (view, projected) in enumerate(zip(views, projector_sets, strict=True)):
        for d, corners in enumerate((*view.camera, projected)):
            device += [d] * len(corners)
            view_index += [v] * len(corners)
            points.append(_board_points(board, corners))
            pixels.append(corners.points)
    return Observations(
        np.array(device), np.array(view_index), np.concatenate(points), np.concatenate(pixels)
    )


def _stereo(
    views: list[BoardView],
    projector_sets: list[CornerSet],
    board: cv2.aruco.CharucoBoard,
    c: int,
    camera: CameraModel,
    projector: CameraModel,
) -> tuple[np.ndarray, float]:
    """``T_head_cam`` (4, 4) of camera ``c`` from the views both it and the projector saw."""
    objects, in_camera, in_projector = [], [], []
    for view, projected in zip(views, projector_sets, strict=True):
        ids, cam_points, proj_points = _common(view.camera[c], projected)
        if len(ids) >= MIN_CORNERS:
            objects.append(np.asarray(board.getChessboardCorners(), dtype=np.float32)[ids])
            in_camera.append(cam_points.astype(np.float32))
            in_projector.append(proj_points.astype(np.float32))
    if len(objects) < MIN_VIEWS:
        raise CalibrationError(
            f"cam{c} and projector share only {len(objects)} usable views (need {MIN_VIEWS})"
        )
    rms, _, _, _, _, R, t, _, _ = cv2.stereoCalibrate(
        objects,
        in_camera,
        in_projector,
        camera.matrix,
        np.asarray(camera.distortion),
        projector.matrix,
        np.asarray(projector.distortion),
        (camera.width, camera.height),
        flags=cv2.CALIB_FIX_INTRINSIC,
        criteria=CRITERIA,
    )
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, np.asarray(t).ravel()
    return T, float(rms)


def _dense_observations(views: list[BoardView]) -> DenseObservations:
    camera, view_index, pixels, projector = [], [], [], []
    for v, view in enumerate(views):
        for c, samples in enumerate(view.dense):
            camera += [c] * len(samples)
            view_index += [v] * len(samples)
            pixels.append(samples.pixels)
            projector.append(samples.projector)
    if not pixels:
        return DenseObservations(
            np.zeros(0, int), np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 2))
        )
    return DenseObservations(
        np.array(camera), np.array(view_index), np.concatenate(pixels), np.concatenate(projector)
    )
