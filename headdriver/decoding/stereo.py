"""Camera-to-camera triangulation through equal phase (docs/decisions/0007), head frame, mm.

Each pixel of camera A keeps its own ray; its depth is where camera B sees the same projector
column. The projector only labels the surface: its optics drop out of the depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from headdriver.camera_model import CameraModel

STEREO_ITERATIONS = 6
CONVERGED_PX = 1e-3
"""Projector columns: |B's column - A's column| at the last step, well below the columns'
noise."""


@dataclass(frozen=True)
class StereoResult:
    """For camera A's pixels (h, w): points (h, w, 3) float32 head frame (the stereo point
    where matched, the guess where no partner was found, NaN where rejected or no guess),
    ``sigma_mm`` the predicted 1 sigma along the ray where matched (elsewhere the guess's, or
    NaN), ``matched`` True where stereo placed the point, ``rejected`` True where it found a
    false match."""

    points: np.ndarray
    sigma_mm: np.ndarray
    matched: np.ndarray
    rejected: np.ndarray


@numba.njit(cache=True, inline="always")
def _project(
    X: float,
    Y: float,
    Z: float,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    k1: float,
    k2: float,
    p1: float,
    p2: float,
    k3: float,
) -> tuple[float, float]:  # pragma: no cover - compiled
    x, y = X / Z, Y / Z
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return fx * xd + cx, fy * yd + cy


@numba.njit(cache=True, inline="always")
def _sample(
    position: np.ndarray, noise: np.ndarray, u: float, v: float
) -> tuple[float, float, float, float]:  # pragma: no cover - compiled
    """Bilinear column, its gradient (du, dv) and noise sigma at (u, v); NaN if a corner is
    missing."""
    h, w = position.shape
    i, j = int(np.floor(u)), int(np.floor(v))
    if i < 0 or j < 0 or i >= w - 1 or j >= h - 1:
        return np.nan, 0.0, 0.0, 0.0
    a, b = u - i, v - j
    p00, p10, p01, p11 = (
        position[j, i],
        position[j, i + 1],
        position[j + 1, i],
        position[j + 1, i + 1],
    )
    value = (p00 * (1 - a) + p10 * a) * (1 - b) + (p01 * (1 - a) + p11 * a) * b
    du = (p10 - p00) * (1 - b) + (p11 - p01) * b
    dv = (p01 - p00) * (1 - a) + (p11 - p10) * a
    weights2 = ((1 - a) * (1 - b)) ** 2 * noise[j, i] ** 2 + (a * (1 - b)) ** 2 * noise[
        j, i + 1
    ] ** 2
    weights2 += ((1 - a) * b) ** 2 * noise[j + 1, i] ** 2 + (a * b) ** 2 * noise[j + 1, i + 1] ** 2
    return value, du, dv, np.sqrt(weights2)


@numba.njit(parallel=True, cache=True)
def stereo_depths(
    position_a: np.ndarray,
    noise_a: np.ndarray,
    points: np.ndarray,
    rays: np.ndarray,
    R_a: np.ndarray,
    t_a: np.ndarray,
    position_b: np.ndarray,
    noise_b: np.ndarray,
    R_b: np.ndarray,
    t_b: np.ndarray,
    intrinsics_b: np.ndarray,
    max_shift_mm: float,
    sigma_mm: np.ndarray,
    state: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Per pixel of A with a finite guess in ``points`` (h, w, 3) head frame, replaced in
    place by the result (NaN for a false match) and, where matched, its ``sigma_mm`` (the
    depth per column of mismatch times the two columns' noise ``noise_a`` and B's
    interpolated ``noise_b``, px): Newton along A's ray
    (``rays`` (h*w, 3) unit, A's frame; ``R_a``, ``t_a`` A to head) until B's column
    (``position_b``; ``R_b``, ``t_b`` head to B; ``intrinsics_b`` fx fy cx cy k1 k2 p1 p2 k3)
    equals A's. ``state``: 0 no guess, 1 matched, 2 no partner, 3 false match."""
    h, w = position_a.shape
    fx, fy, cx, cy, k1, k2, p1, p2, k3 = intrinsics_b
    for y in numba.prange(h):
        for x in range(w):
            state[y, x] = 0
            gx, gy, gz = points[y, x, 0], points[y, x, 1], points[y, x, 2]
            if not np.isfinite(gz):
                continue
            i = y * w + x
            dx = R_a[0, 0] * rays[i, 0] + R_a[0, 1] * rays[i, 1] + R_a[0, 2] * rays[i, 2]
            dy = R_a[1, 0] * rays[i, 0] + R_a[1, 1] * rays[i, 1] + R_a[1, 2] * rays[i, 2]
            dz = R_a[2, 0] * rays[i, 0] + R_a[2, 1] * rays[i, 1] + R_a[2, 2] * rays[i, 2]
            s0 = (gx - t_a[0]) * dx + (gy - t_a[1]) * dy + (gz - t_a[2]) * dz
            s, slope, residual, sigma = s0, 0.0, np.nan, 0.0
            for _ in range(STEREO_ITERATIONS):
                X, Y, Z = t_a[0] + s * dx, t_a[1] + s * dy, t_a[2] + s * dz
                bx = R_b[0, 0] * X + R_b[0, 1] * Y + R_b[0, 2] * Z + t_b[0]
                by = R_b[1, 0] * X + R_b[1, 1] * Y + R_b[1, 2] * Z + t_b[1]
                bz = R_b[2, 0] * X + R_b[2, 1] * Y + R_b[2, 2] * Z + t_b[2]
                ex = R_b[0, 0] * dx + R_b[0, 1] * dy + R_b[0, 2] * dz
                ey = R_b[1, 0] * dx + R_b[1, 1] * dy + R_b[1, 2] * dz
                ez = R_b[2, 0] * dx + R_b[2, 1] * dy + R_b[2, 2] * dz
                u, v = _project(bx, by, bz, fx, fy, cx, cy, k1, k2, p1, p2, k3)
                eps = 0.01
                u2, v2 = _project(
                    bx + eps * ex, by + eps * ey, bz + eps * ez, fx, fy, cx, cy, k1, k2, p1, p2, k3
                )
                value, du, dv, sigma = _sample(position_b, noise_b, u, v)
                if not np.isfinite(value):
                    residual = np.nan
                    break
                slope = (du * (u2 - u) + dv * (v2 - v)) / eps
                residual = value - position_a[y, x]
                if slope == 0.0:
                    break
                s -= residual / slope
                if abs(residual) < 0.1 * CONVERGED_PX:
                    break
            if not np.isfinite(residual) or slope == 0.0 or abs(residual) > CONVERGED_PX:
                state[y, x] = 2
                continue
            if abs(s - s0) > max_shift_mm:
                state[y, x] = 3
                points[y, x, 0] = points[y, x, 1] = points[y, x, 2] = np.nan
                continue
            state[y, x] = 1
            points[y, x, 0], points[y, x, 1], points[y, x, 2] = (
                t_a[0] + s * dx,
                t_a[1] + s * dy,
                t_a[2] + s * dz,
            )
            sigma_mm[y, x] = np.sqrt(noise_a[y, x] ** 2 + sigma * sigma) / abs(slope)


def stereo_triangulate(
    position_a: np.ndarray,
    guess_a: np.ndarray,
    camera_a: CameraModel,
    T_head_a: np.ndarray,
    position_b: np.ndarray,
    camera_b: CameraModel,
    T_head_b: np.ndarray,
    noise_a: np.ndarray,
    noise_b: np.ndarray,
    *,
    max_shift_mm: float,
    out: tuple[np.ndarray, np.ndarray] | None = None,
) -> StereoResult:
    """Camera A's points through equal phase with camera B.

    The depth along A's ray is where B sees the same projector column (absolute phase) as the
    pixel does. The projector's intrinsics, distortion, gamma and pixel structure drop out:
    the depth rests on the two cameras' calibration (ChArUco corners, well determined) and on
    the phase noise of both. The search starts from the camera-projector point and runs
    Newton's method along A's ray on B's bilinearly interpolated column map (all four
    neighbours must be decoded). A pixel whose partner is missing (B cannot see the spot, or
    its phase there was filtered) keeps the camera-projector point; one whose equal-phase
    depth lies more than ``max_shift_mm`` from it is a false match and is dropped.

    position_a, position_b: (h, w) float32 projector columns (NaN: none); guess_a (h, w, 3)
    float32 head frame, A's camera-projector points; noise_a, noise_b (h, w) float32 sigma
    of the columns, px. ``out``: (points (h, w, 3), sigma_mm (h, w)) float32 C-contiguous
    arrays to write the result into, holding the guess and its sigma (they may be
    ``guess_a`` itself, as with numpy's ``out=``); otherwise new arrays are made and the
    inputs are not modified.
    """
    h, w = position_a.shape
    if out is None:
        out = (np.array(guess_a, dtype=np.float32, order="C"), np.full((h, w), np.nan, np.float32))
    points, sigma_mm = out
    if (
        points.dtype != np.float32
        or sigma_mm.dtype != np.float32
        or not (points.flags.c_contiguous and sigma_mm.flags.c_contiguous)
    ):
        raise ValueError("out must be C-contiguous float32 arrays")
    state = np.empty((h, w), dtype=np.uint8)
    T_b_head = np.linalg.inv(T_head_b)
    intrinsics = np.array(
        [camera_b.fx, camera_b.fy, camera_b.cx, camera_b.cy, *camera_b.distortion], dtype=np.float64
    )
    stereo_depths(
        position_a,
        np.ascontiguousarray(noise_a, dtype=np.float32),
        points,
        camera_a.pixel_grid_rays(),
        np.ascontiguousarray(T_head_a[:3, :3]),
        T_head_a[:3, 3].copy(),
        np.ascontiguousarray(position_b, dtype=np.float32),
        np.ascontiguousarray(noise_b, dtype=np.float32),
        np.ascontiguousarray(T_b_head[:3, :3]),
        T_b_head[:3, 3].copy(),
        intrinsics,
        float(max_shift_mm),
        sigma_mm,
        state,
    )
    return StereoResult(points, sigma_mm, state == 1, state == 3)
