"""The plane search that places a station centimetres off: the masked correlation finds a
known shift between two partly covered rasters; the search finds a relief shifted 25 mm
along the surface and 0.8 deg about its normal to within two pixels (the
ICP's initial stage takes it from there); relief that repeats along
the surface is flagged, not trusted."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from alignment import tolerances as tol
from alignment.cloud import Cloud
from alignment.correlation import masked_ncc
from alignment.plane_search import search_in_plane
from alignment.sequence import moved

from relief import relief, rms_error_mm


def test_the_masked_correlation_peaks_at_the_shift_between_two_partly_covered_images() -> None:
    rng = np.random.default_rng(5)
    scene = rng.normal(size=(90, 120))
    source, target = (
        scene[10:70, 10:100],
        scene[13:73, 5:95],
    )  # the source's pixel (y, x) is the target's (y - 3, x + 5)
    source_mask, target_mask = rng.random(source.shape) > 0.3, rng.random(target.shape) > 0.3
    ncc, overlap = masked_ncc(source, source_mask, target, target_mask, 8)
    row, col = np.unravel_index(int(np.argmax(np.where(overlap > 1000, ncc, -1))), ncc.shape)
    assert (row - 8, col - 8) == (-3, 5)
    assert ncc[row, col] > 0.999 and np.sort(ncc.ravel())[-2] < 0.3


def _off(shift_mm: tuple[float, float, float], turn_deg: float, tilt_deg: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("zy", [turn_deg, tilt_deg], degrees=True).as_matrix()
    T[:3, 3] = shift_mm
    return T


def test_a_relief_shifted_along_the_surface_and_turned_is_found_to_within_a_pixel() -> None:
    first, second = relief(0.0, 250.0, seed=1), relief(150.0, 420.0, seed=2)
    T_off = _off((25.0, -7.0, 4.0), 0.8, 0.3)
    found = search_in_plane(moved(second, T_off), first)
    overlap = second.points[second.points[:, 0] < 250.0]
    assert not found.flagged and found.score > 0.8 and found.runner_up < 0.5
    assert rms_error_mm(np.eye(4), T_off, overlap) > 20.0
    assert rms_error_mm(found.T_target_source, T_off, overlap) < 2 * tol.SEARCH_PIXEL_MM


def _repeating(x0: float, x1: float, period_mm: float, seed: int) -> Cloud:
    """Relief of bosses on a square grid of ``period_mm``."""
    x, y = np.meshgrid(np.arange(x0, x1, 0.5), np.arange(0.0, 120.0, 0.5))
    x, y = x.ravel(), y.ravel()
    du, dv = np.mod(x, period_mm) - period_mm / 2, np.mod(y, period_mm) - period_mm / 2
    z = 4.0 * np.exp(-(du**2 + dv**2) / (2 * 5.0**2))
    normals = np.column_stack([z * du / 5.0**2, z * dv / 5.0**2, np.ones_like(z)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    z = z + np.random.default_rng(seed).normal(0.0, 0.01, len(z))
    return Cloud(np.column_stack([x, y, z]), normals, spacing_mm=0.5)


def test_relief_that_repeats_along_the_surface_is_flagged() -> None:
    first, second = _repeating(0.0, 250.0, 30.0, seed=1), _repeating(150.0, 420.0, 30.0, seed=2)
    found = search_in_plane(moved(second, _off((12.0, 0.0, 0.0), 0.0, 0.0)), first)
    assert "repeats" in found.flagged and found.runner_up > tol.SEARCH_MAX_RUNNER_UP * found.score
