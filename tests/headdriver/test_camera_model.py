"""The camera model projects and back-projects consistently, distortion included."""

from __future__ import annotations

import numpy as np

from headdriver.camera_model import CameraModel

CAMERA = CameraModel(3376, 2704, 5962.0, 5965.0, 1690.3, 1349.1, (-0.08, 0.12, 2e-4, -1e-4, -0.05))


def test_project_inverts_rays_across_the_image() -> None:
    rng = np.random.default_rng(3)
    pixels = np.stack([rng.uniform(0, 3375, 500), rng.uniform(0, 2703, 500)], axis=1)
    points = CAMERA.rays(pixels) * rng.uniform(300, 800, (500, 1))
    np.testing.assert_allclose(CAMERA.project(points), pixels, atol=1e-6)


def test_distortion_moves_the_corners() -> None:
    corner = np.array([[0.0, 0.0]])
    ideal = CameraModel(3376, 2704, 5962.0, 5965.0, 1690.3, 1349.1)
    shift = np.linalg.norm(CAMERA.project(ideal.rays(corner)) - corner)
    assert 5 < shift < 100  # barrel distortion of a few tens of pixels at the corner


def test_pixel_grid_rays_match_exact_rays() -> None:
    small = CameraModel(400, 300, 700.0, 700.0, 201.0, 148.0, CAMERA.distortion)
    grid = small.pixel_grid_rays().reshape(300, 400, 3)
    rng = np.random.default_rng(4)
    rows, cols = rng.integers(0, 300, 200), rng.integers(0, 400, 200)
    exact = small.rays(np.stack([cols, rows], axis=1).astype(float))
    np.testing.assert_allclose(grid[rows, cols], exact, atol=2e-7)


def test_scaled_model_sees_the_same_rays() -> None:
    half = CAMERA.scaled(0.5)
    assert (half.width, half.height) == (1688, 1352)
    # the centre of half-resolution pixel (i, j) is the centre of full pixels 2i..2i+1
    np.testing.assert_allclose(
        half.rays(np.array([[100.0, 80.0]])), CAMERA.rays(np.array([[200.5, 160.5]])), atol=1e-9
    )
