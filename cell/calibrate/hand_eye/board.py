"""The calibration board seen from the head: its corners' reprojection and its pose per view (a
view: one robot pose with the board's ChArUco corners found in each camera). Millimetres, pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from headdriver.calibration.board_points import CornerSet
from headdriver.camera_model import CameraModel


@dataclass(frozen=True)
class HandEyeView:
    """One pose: ``T_base_flange`` (4, 4) float64 mm as the arm reported it, and the board's
    corners found in each camera (``corners[c]``: ids and (k, 2) pixels)."""

    T_base_flange: np.ndarray
    corners: tuple[CornerSet, ...]


@dataclass(frozen=True)
class HeadOptics:
    """What the head calibration gives for reprojecting: per camera its model at the images'
    resolution and ``T_head_cam`` (4, 4)."""

    cameras: tuple[CameraModel, ...]
    T_head_cams: tuple[np.ndarray, ...]


def transform(rotvec: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(4, 4) from a rotation vector (3,) rad and a translation (3,) mm."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = Rotation.from_rotvec(rotvec).as_matrix(), translation
    return T


def perturbed(T: np.ndarray, step: np.ndarray) -> np.ndarray:
    """``T`` moved by ``step`` (6,): rotation vector and translation in T's own frame."""
    return T @ transform(step[:3], step[3:])


def reprojection(
    T_cam_board: np.ndarray, camera: CameraModel, board_points: np.ndarray, pixels: np.ndarray
) -> np.ndarray:
    """(k, 2) projected minus found pixels of board corners ``board_points`` (k, 3) mm."""
    rvec = cv2.Rodrigues(T_cam_board[:3, :3])[0]
    projected, _ = cv2.projectPoints(
        board_points, rvec, T_cam_board[:3, 3], camera.matrix, np.asarray(camera.distortion)
    )
    return projected.reshape(-1, 2) - pixels


def board_corners_mm(board: cv2.aruco.CharucoBoard) -> np.ndarray:
    """(k, 3) float64 the board's chessboard corners in its frame (float64 for ``solvePnP``:
    docs/library-traps.md "OpenCV (4.14)")."""
    return np.asarray(board.getChessboardCorners(), dtype=np.float64)


def view_residuals(
    T_head_board: np.ndarray,
    view: HandEyeView,
    optics: HeadOptics,
    corner_points: np.ndarray,
    min_corners: int,
) -> np.ndarray:
    """(2m,) reprojection residuals px of ``view``'s corners in every camera that saw at least
    ``min_corners``, the board (corners ``corner_points`` (k, 3) mm) at ``T_head_board``."""
    parts = [
        reprojection(
            np.linalg.inv(T_head_cam) @ T_head_board, camera, corner_points[found.ids], found.points
        ).ravel()
        for found, camera, T_head_cam in zip(
            view.corners, optics.cameras, optics.T_head_cams, strict=True
        )
        if len(found) >= min_corners
    ]
    return np.concatenate(parts) if parts else np.zeros(0)


def board_in_head(
    view: HandEyeView, optics: HeadOptics, board: cv2.aruco.CharucoBoard, *, min_corners: int
) -> np.ndarray | None:
    """``T_head_board`` (4, 4) of one view from both cameras, or None where no camera saw
    ``min_corners`` corners: a planar pose in the camera that saw most corners, then refined
    over the reprojection error in both, the head calibration's intrinsics and ``T_head_cams``
    held fixed."""
    counts = [len(found) for found in view.corners]
    best = int(np.argmax(counts))
    if counts[best] < min_corners:
        return None
    found, camera = view.corners[best], optics.cameras[best]
    corner_points = board_corners_mm(board)
    object_points = corner_points[found.ids]
    ok, rvec, tvec = cv2.solvePnP(
        object_points,
        found.points,
        camera.matrix,
        np.asarray(camera.distortion),
        flags=cv2.SOLVEPNP_IPPE,
    )
    if not ok:
        return None
    start = optics.T_head_cams[best] @ transform(rvec.ravel(), tvec.ravel())
    fit = least_squares(
        lambda step: view_residuals(
            perturbed(start, step), view, optics, corner_points, min_corners
        ),
        np.zeros(6),
        x_scale=np.array([1e-3] * 3 + [0.1] * 3),
        method="lm",
    )
    return perturbed(start, fit.x)


def board_poses(
    views: Sequence[HandEyeView],
    optics: HeadOptics,
    board: cv2.aruco.CharucoBoard,
    *,
    min_corners: int,
) -> tuple[list[HandEyeView], list[np.ndarray]]:
    """The views where the board was seen, and ``T_head_board`` of each."""
    kept, poses = [], []
    for view in views:
        pose = board_in_head(view, optics, board, min_corners=min_corners)
        if pose is not None:
            kept.append(view)
            poses.append(pose)
    return kept, poses
