"""The head calibration solver recovers a known head from exact board observations, and
degrades gracefully with noise."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from headdriver.calibration.board_points import CornerSet
from headdriver.calibration.solve import BoardView, CalibrationError, calibrate_head
from headdriver.camera_model import CameraModel
from headdriver.head_design import NOMINAL_HEAD

BOARD = cv2.aruco.CharucoBoard(
    (20, 15), 20.0, 15.0, cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_250)
)
SCALE = 0.25


def _true_head():
    cameras = [NOMINAL_HEAD.camera_model().scaled(SCALE) for _ in range(2)]
    cameras = [
        CameraModel(c.width, c.height, c.fx * f, c.fy * f, c.cx + dx, c.cy + dy, d)
        for c, f, dx, dy, d in zip(
            cameras,
            (1.003, 0.998),
            (3.0, -2.0),
            (-1.5, 2.5),
            ((-0.08, 0.11, 1e-4, -2e-4, -0.04), (-0.07, 0.13, -1e-4, 1e-4, -0.06)),
            strict=True,
        )
    ]
    p = NOMINAL_HEAD.projector_model()
    projector = CameraModel(
        p.width,
        p.height,
        p.fx * 1.002,
        p.fy * 1.0025,
        p.cx + 6.0,
        p.cy - 4.0,
        (0.03, -0.02, 1e-4, 0.0, 0.0),
    )
    extrinsics = [NOMINAL_HEAD.T_head_cam(i) for i in range(2)]
    for T, (ax, shift) in zip(
        extrinsics,
        (((0.1, -0.2, 0.05), (0.4, -0.3, 0.2)), ((-0.15, 0.1, 0.1), (-0.2, 0.5, -0.3))),
        strict=True,
    ):
        T[:3, :3] = T[:3, :3] @ Rotation.from_euler("xyz", ax, degrees=True).as_matrix()
        T[:3, 3] += shift
    return cameras, extrinsics, projector


def _views(cameras, extrinsics, projector, noise_px: float, count: int = 14):
    rng = np.random.default_rng(1)
    corners = np.asarray(BOARD.getChessboardCorners(), dtype=np.float64)
    views = []
    for k in range(count):
        angle = 2 * np.pi * k / count
        R = Rotation.from_euler(
            "xyz", [25 * np.cos(angle), 25 * np.sin(angle), rng.uniform(-15, 15)], degrees=True
        ).as_matrix()
        centre = np.array([200.0, 150.0, 0.0])
        T_head_board = np.eye(4)
        T_head_board[:3, :3] = R
        T_head_board[:3, 3] = np.array([0.0, 0.0, 500.0 * rng.uniform(0.92, 1.08)]) - R @ centre
        points = corners @ T_head_board[:3, :3].T + T_head_board[:3, 3]
        seen = []
        for model, T in zip(cameras, extrinsics, strict=True):
            local = points @ np.linalg.inv(T)[:3, :3].T + np.linalg.inv(T)[:3, 3]
            seen.append(_visible(model, local, noise_px, rng))
        in_projector = _visible(projector, points, noise_px, rng)
        views.append(BoardView(tuple(seen), (in_projector, in_projector)))
    return views


def _visible(model: CameraModel, local: np.ndarray, noise_px: float, rng) -> CornerSet:
    pixels = model.project(local)
    inside = (
        (pixels[:, 0] > 5)
        & (pixels[:, 0] < model.width - 5)
        & (pixels[:, 1] > 5)
        & (pixels[:, 1] < model.height - 5)
    )
    ids = np.flatnonzero(inside)
    return CornerSet(ids, pixels[ids] + noise_px * rng.standard_normal((len(ids), 2)))


def _sizes(cameras):
    return tuple((c.width, c.height) for c in cameras)


def test_exact_observations_give_the_exact_head() -> None:
    cameras, extrinsics, projector = _true_head()
    result = calibrate_head(
        _views(cameras, extrinsics, projector, 0.0),
        BOARD,
        _sizes(cameras),
        (projector.width, projector.height),
    )
    for estimated, true in zip(
        (*result.cameras, result.projector), (*cameras, projector), strict=True
    ):
        np.testing.assert_allclose(
            [estimated.fx, estimated.fy, estimated.cx, estimated.cy],
            [true.fx, true.fy, true.cx, true.cy],
            atol=1e-4,
        )
        np.testing.assert_allclose(estimated.distortion, true.distortion, atol=1e-5)
    for estimated, true in zip(result.T_head_cams, extrinsics, strict=True):
        np.testing.assert_allclose(estimated, true, atol=1e-5)
    assert result.report["bundle_rms_px"] < 1e-4


def test_noisy_observations_stay_close() -> None:
    cameras, extrinsics, projector = _true_head()
    result = calibrate_head(
        _views(cameras, extrinsics, projector, 0.08),
        BOARD,
        _sizes(cameras),
        (projector.width, projector.height),
    )
    assert 0.04 < result.report["bundle_rms_px"] < 0.12
    for estimated, true in zip(result.cameras, cameras, strict=True):
        assert abs(estimated.fx / true.fx - 1) < 5e-4
    for estimated, true in zip(result.T_head_cams, extrinsics, strict=True):
        assert np.linalg.norm(estimated[:3, 3] - true[:3, 3]) < 0.5


def test_too_few_views_are_refused() -> None:
    cameras, extrinsics, projector = _true_head()
    with pytest.raises(CalibrationError, match="usable views"):
        calibrate_head(
            _views(cameras, extrinsics, projector, 0.0, count=4),
            BOARD,
            _sizes(cameras),
            (projector.width, projector.height),
        )
