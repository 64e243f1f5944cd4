"""From per-pixel maps to point lists: the valid pixels of each camera in row-major order,
with normals from the organised pixel grid. Head frame, mm."""

from __future__ import annotations

import numba
import numpy as np

MAX_NORMAL_STEP_PX = 8
"""The widest grid stencil a normal is taken over (pixels either side)."""


@numba.njit(cache=True, inline="always")
def _normal_step(
    points: np.ndarray, y: int, x: int, baseline_mm: float
) -> int:  # pragma: no cover - compiled
    """Pixels either side that span about ``baseline_mm`` at (y, x), from the local point
    spacing along the row (1 where it is unknown)."""
    h, w, _ = points.shape
    if x == 0 or x == w - 1:
        return 1
    dx = points[y, x + 1, 0] - points[y, x - 1, 0]
    dy = points[y, x + 1, 1] - points[y, x - 1, 1]
    dz = points[y, x + 1, 2] - points[y, x - 1, 2]
    spacing = 0.5 * np.sqrt(dx * dx + dy * dy + dz * dz)
    if not np.isfinite(spacing) or spacing <= 0.0:
        return 1
    return max(1, min(MAX_NORMAL_STEP_PX, int(round(0.5 * baseline_mm / spacing))))


@numba.njit(cache=True, inline="always")
def _stencil_normal(
    points: np.ndarray, y: int, x: int, s: int, camera_centre: np.ndarray
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Unit normal at pixel (y, x) from its grid neighbours s pixels away, facing
    ``camera_centre``; NaN where one is missing or off the grid."""
    h, w, _ = points.shape
    if y < s or x < s or y + s > h - 1 or x + s > w - 1:
        return np.nan, np.nan, np.nan
    ax, ay, az = (
        points[y, x + s, 0] - points[y, x - s, 0],
        points[y, x + s, 1] - points[y, x - s, 1],
        points[y, x + s, 2] - points[y, x - s, 2],
    )
    bx, by, bz = (
        points[y + s, x, 0] - points[y - s, x, 0],
        points[y + s, x, 1] - points[y - s, x, 1],
        points[y + s, x, 2] - points[y - s, x, 2],
    )
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    if not np.isfinite(length) or length == 0.0:
        return np.nan, np.nan, np.nan
    facing = (
        (camera_centre[0] - points[y, x, 0]) * nx
        + (camera_centre[1] - points[y, x, 1]) * ny
        + (camera_centre[2] - points[y, x, 2]) * nz
    )
    scale = (1.0 if facing >= 0 else -1.0) / length
    return nx * scale, ny * scale, nz * scale


@numba.njit(cache=True, inline="always")
def _grid_normal(
    points: np.ndarray, y: int, x: int, camera_centre: np.ndarray, baseline_mm: float
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Unit normal at pixel (y, x) over about ``baseline_mm`` of the surface (the widest
    stencil up to that whose four neighbours exist), facing ``camera_centre``; NaN where even
    the direct neighbours are missing."""
    for s in range(_normal_step(points, y, x, baseline_mm), 0, -1):
        nx, ny, nz = _stencil_normal(points, y, x, s, camera_centre)
        if np.isfinite(nx):
            return nx, ny, nz
    return np.nan, np.nan, np.nan


@numba.njit(parallel=True, cache=True)
def compact_pixels(
    valid: np.ndarray,
    points: np.ndarray,
    camera_centre: np.ndarray,
    normal_baseline_mm: float,
    modulation: np.ndarray,
    sigma: np.ndarray,
    camera_index: int,
    first_rows: np.ndarray,
    out_points: np.ndarray,
    out_normals: np.ndarray,
    out_modulation: np.ndarray,
    out_sigma: np.ndarray,
    out_camera: np.ndarray,
    out_pixel: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Copy the valid pixels of one camera into the point lists: image row y starts at list
    row ``first_rows[y]``. ``points`` (h, w, 3) head frame (NaN where not measured); normals
    from the grid over about ``normal_baseline_mm`` (facing ``camera_centre`` (3,));
    ``valid``, ``modulation``, ``sigma`` (h, w)."""
    h, w = valid.shape
    for y in numba.prange(h):
        row = first_rows[y]
        for x in range(w):
            if valid[y, x]:
                for k in range(3):
                    out_points[row, k] = points[y, x, k]
                out_normals[row, 0], out_normals[row, 1], out_normals[row, 2] = _grid_normal(
                    points, y, x, camera_centre, normal_baseline_mm
                )
                out_modulation[row] = modulation[y, x]
                out_sigma[row] = sigma[y, x]
                out_camera[row] = camera_index
                out_pixel[row, 0], out_pixel[row, 1] = x, y
                row += 1


def first_rows(valid: np.ndarray, start: int) -> np.ndarray:
    """(h,) int64: the list row where each image row's valid pixels begin, from ``start``."""
    counts = np.count_nonzero(valid, axis=1)
    return start + np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
