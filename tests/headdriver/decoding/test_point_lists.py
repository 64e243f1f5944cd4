"""Grid normals: taken across about a fixed stretch of surface, so that point noise at full
resolution does not tilt them; exact on a sphere, and still given next to a hole."""

from __future__ import annotations

import numpy as np

from headdriver.decoding.point_lists import compact_pixels, first_rows

SPACING_MM = 0.09  # the demo section's point spacing at full resolution
CENTRE = np.array([0.0, 0.0, 0.0], np.float32)  # the camera, looking along +z


def _grid(depth: np.ndarray) -> np.ndarray:
    h, w = depth.shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float64) * SPACING_MM
    return np.stack([x - x.mean(), y - y.mean(), depth], axis=-1).astype(np.float32)


def _normals(points: np.ndarray, baseline_mm: float) -> np.ndarray:
    valid = np.isfinite(points).all(axis=2)
    n = int(valid.sum())
    out = [
        np.empty((n, 3), np.float32),
        np.empty((n, 3), np.float32),
        np.empty(n, np.float32),
        np.empty(n, np.float32),
        np.empty(n, np.uint8),
        np.empty((n, 2), np.uint16),
    ]
    h, w = valid.shape
    compact_pixels(
        valid,
        points,
        CENTRE,
        baseline_mm,
        np.ones((h, w), np.float32),
        np.ones((h, w), np.float32),
        0,
        first_rows(valid, 0),
        *out,
    )
    normals = np.full((h, w, 3), np.nan, np.float32)
    normals[valid] = out[1]
    return normals


def _tilt_deg(normals: np.ndarray, truth: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.abs((normals * truth).sum(axis=-1)), 0.0, 1.0)))


def test_a_noisy_plane_gets_normals_over_the_baseline_not_the_pixel() -> None:
    depth = 400.0 + np.random.default_rng(3).normal(0.0, 0.015, (80, 80))  # 15 um of point noise
    points = _grid(depth)
    inner = (slice(10, -10), slice(10, -10))
    direct = _tilt_deg(_normals(points, baseline_mm=0.0), np.array([0.0, 0.0, -1.0]))[inner]
    wide = _tilt_deg(_normals(points, baseline_mm=0.8), np.array([0.0, 0.0, -1.0]))[inner]
    assert np.median(direct) > 6.0  # neighbours 0.18 mm apart
    assert np.median(wide) < 0.3 * np.median(direct)  # 0.72 mm apart: about a quarter
    assert (_normals(points, 0.8)[inner][..., 2] < 0).all()  # facing the camera


def test_a_sphere_keeps_its_normals_and_a_hole_falls_back_to_nearer_neighbours() -> None:
    h = w = 60
    y, x = (np.mgrid[0:h, 0:w].astype(np.float64) - 29.5) * SPACING_MM
    radius = 3.0  # a 6 mm boss, carved relief's scale
    depth = 400.0 - np.sqrt(np.clip(radius**2 - x**2 - y**2, 0.0, None))
    points = _grid(depth)
    truth = np.stack([x, y, depth - 400.0], axis=-1) / radius
    points[30, 34] = (
        np.nan
    )  # a hole four pixels to the right of (30, 30): its 4-pixel stencil is cut
    normals = _normals(points, baseline_mm=0.8)
    tilt = _tilt_deg(normals, truth)
    off_axis = np.hypot(x, y) / radius
    assert np.nanmax(tilt[off_axis < 0.6]) < 0.5  # up to 37 degrees of slope
    assert np.nanmax(tilt[off_axis < 0.8]) < 2.0  # 53 degrees: well inside lacquer's 5-degree lobe
    assert np.isfinite(normals[30, 30]).all() and tilt[30, 30] < 0.5  # from the 3-pixel stencil
    assert np.isnan(normals[30, 34]).all()
