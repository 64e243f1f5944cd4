"""Camera-to-camera triangulation through equal phase, against an analytic scene: two
distorted cameras and a projector facing a known tilted plane, the projector columns of every
pixel computed exactly."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from headdriver.camera_model import CameraModel
from headdriver.decoding.stereo import stereo_triangulate

PROJECTOR = CameraModel(320, 200, 700.0, 700.0, 160.0, 100.0, (0.03, -0.02, 0.0, 0.0, 0.0))
CAMERAS = (
    CameraModel(240, 180, 520.0, 521.0, 118.0, 91.0, (-0.08, 0.12, 0.0005, -0.0003, -0.05)),
    CameraModel(240, 180, 518.0, 517.0, 122.0, 88.0, (-0.07, 0.10, -0.0002, 0.0004, -0.04)),
)
PLANE_POINT = np.array([5.0, -3.0, 500.0])
PLANE_NORMAL = np.array([0.15, -0.1, -1.0]) / np.linalg.norm([0.15, -0.1, -1.0])


def _T_head_cam(side: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("y", -side * 22.0, degrees=True).as_matrix()
    T[:3, 3] = [side * 200.0, 2.0 * side, 5.0]
    return T


T_HEAD_CAMS = (_T_head_cam(-1.0), _T_head_cam(1.0))


def _plane_maps(index: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact head-frame points (h, w, 3) on the plane and projector columns (h, w)."""
    camera, T = CAMERAS[index], T_HEAD_CAMS[index]
    rays = camera.pixel_grid_rays().astype(np.float64) @ T[:3, :3].T
    t = ((PLANE_POINT - T[:3, 3]) @ PLANE_NORMAL) / (rays @ PLANE_NORMAL)
    points = T[:3, 3] + t[:, None] * rays
    columns = PROJECTOR.project(points)[:, 0]
    shape = (camera.height, camera.width)
    return points.reshape(shape + (3,)), columns.reshape(shape).astype(np.float32)


def _shifted_along_rays(points: np.ndarray, index: int, shift_mm: float) -> np.ndarray:
    centre = T_HEAD_CAMS[index][:3, 3]
    rays = points - centre
    return (points + shift_mm * rays / np.linalg.norm(rays, axis=-1, keepdims=True)).astype(
        np.float32
    )


@pytest.fixture(scope="module")
def scene() -> tuple:
    return _plane_maps(0), _plane_maps(1)


def test_equal_phase_puts_every_point_on_the_plane(scene) -> None:
    (points_a, columns_a), (_, columns_b) = scene
    guess = _shifted_along_rays(points_a, 0, 0.4)  # a camera-projector point 0.4 mm off
    noise = np.full(columns_b.shape, 0.02, np.float32)
    result = stereo_triangulate(
        columns_a,
        guess,
        CAMERAS[0],
        T_HEAD_CAMS[0],
        columns_b,
        CAMERAS[1],
        T_HEAD_CAMS[1],
        noise,
        noise,
        max_shift_mm=1.0,
    )
    assert result.matched.mean() > 0.5, "the cameras overlap on most of the plane"
    error = np.linalg.norm(result.points[result.matched] - points_a[result.matched], axis=1)
    assert error.max() < 2e-3, (
        f"stereo points off the plane's exact points by up to {error.max():.1e} mm"
    )
    # The depth moved by a 0.1 px change of A's column gives the depth per column; the noise
    # is that times A's 0.02 px with B's column interpolated from four pixels of 0.02 px
    # (0.01-0.02 px): 0.0224-0.0283 px.
    moved = stereo_triangulate(
        columns_a + 0.1,
        guess,
        CAMERAS[0],
        T_HEAD_CAMS[0],
        columns_b,
        CAMERAS[1],
        T_HEAD_CAMS[1],
        noise,
        noise,
        max_shift_mm=1.0,
    )
    both = result.matched & moved.matched
    per_column = np.linalg.norm(moved.points[both] - result.points[both], axis=1) / 0.1
    noise_px = result.sigma_mm[both] / per_column
    assert both.mean() > 0.5
    assert np.all((noise_px >= 0.0223) & (noise_px <= 0.0284)), (noise_px.min(), noise_px.max())


def test_pixels_without_a_partner_are_left_to_the_projector(scene) -> None:
    (points_a, columns_a), (_, columns_b) = scene
    hidden = columns_b.copy()
    hidden[:, : hidden.shape[1] // 2] = np.nan  # camera B saw nothing on its left half
    guess = points_a.astype(np.float32)
    noise = np.full(columns_b.shape, 0.02, np.float32)
    full = stereo_triangulate(
        columns_a,
        guess,
        CAMERAS[0],
        T_HEAD_CAMS[0],
        columns_b,
        CAMERAS[1],
        T_HEAD_CAMS[1],
        noise,
        noise,
        max_shift_mm=1.0,
    )
    half = stereo_triangulate(
        columns_a,
        guess,
        CAMERAS[0],
        T_HEAD_CAMS[0],
        hidden,
        CAMERAS[1],
        T_HEAD_CAMS[1],
        noise,
        noise,
        max_shift_mm=1.0,
    )
    lost = full.matched & ~half.matched
    assert lost.sum() > 1000
    assert not half.rejected[lost].any(), "a missing partner is not a false match"
    np.testing.assert_array_equal(
        half.points[lost], guess[lost]
    )  # the camera-projector point stays


def test_a_depth_far_from_the_projector_point_is_a_false_match(scene) -> None:
    (points_a, columns_a), (_, columns_b) = scene
    guess = _shifted_along_rays(points_a, 0, 3.0)
    noise = np.full(columns_b.shape, 0.02, np.float32)
    result = stereo_triangulate(
        columns_a,
        guess,
        CAMERAS[0],
        T_HEAD_CAMS[0],
        columns_b,
        CAMERAS[1],
        T_HEAD_CAMS[1],
        noise,
        noise,
        max_shift_mm=1.0,
    )
    assert result.rejected.sum() > 1000 and not result.matched.any()
    assert np.isnan(result.points[result.rejected]).all()
    assert np.isfinite(guess[result.rejected]).all(), "the input guess is not modified"
