"""Triangulation of a camera pixel with the projector's plane (surface, with distortion) of
equal phase. Head frame (the projector's), mm."""

from __future__ import annotations

import numba
import numpy as np

from headdriver.camera_model import CameraModel

NEWTON_ITERATIONS = 3
"""Newton steps along the ray from the distortion-free plane: enough to converge far below the
phase noise (the tests check it against the reference's Newton)."""


@numba.njit(cache=True, inline="always")
def _projector_u(
    X: float,
    Y: float,
    Z: float,
    dX: float,
    dY: float,
    dZ: float,
    fx: float,
    cx: float,
    k1: float,
    k2: float,
    p1: float,
    p2: float,
    k3: float,
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Projector column (px) of head-frame point (X, Y, Z), Brown-Conrady distortion, and its
    derivative along the direction (dX, dY, dZ)."""
    xn, yn = X / Z, Y / Z
    dxn, dyn = (dX - xn * dZ) / Z, (dY - yn * dZ) / Z
    r2 = xn * xn + yn * yn
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)
    u = fx * (xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)) + cx
    du_dxn = radial + 2.0 * xn * xn * dradial + 2.0 * p1 * yn + 6.0 * p2 * xn
    du_dyn = 2.0 * xn * yn * dradial + 2.0 * p1 * xn + 2.0 * p2 * yn
    return u, fx * (du_dxn * dxn + du_dyn * dyn)


@numba.njit(parallel=True, cache=True)
def triangulate_columns(
    position: np.ndarray,
    valid: np.ndarray,
    rays: np.ndarray,
    R: np.ndarray,
    t: np.ndarray,
    fx: float,
    cx: float,
    k1: float,
    k2: float,
    p1: float,
    p2: float,
    k3: float,
    points: np.ndarray,
    sensitivity: np.ndarray,
) -> None:  # pragma: no cover
    """Points (h, w, 3) float32 (NaN where not valid) where each pixel's ray meets the
    projector column ``position`` (h, w) px; ``sensitivity`` (h, w): mm moved along the ray
    per projector pixel (for the uncertainty). ``rays`` (h*w, 3): unit rays, camera frame;
    ``R``, ``t``: camera to head."""
    h, w = position.shape
    for y in numba.prange(h):
        for x in range(w):
            points[y, x, 0] = points[y, x, 1] = points[y, x, 2] = np.nan
            sensitivity[y, x] = np.nan
            if not valid[y, x]:
                continue
            i = y * w + x
            dx = R[0, 0] * rays[i, 0] + R[0, 1] * rays[i, 1] + R[0, 2] * rays[i, 2]
            dy = R[1, 0] * rays[i, 0] + R[1, 1] * rays[i, 1] + R[1, 2] * rays[i, 2]
            dz = R[2, 0] * rays[i, 0] + R[2, 1] * rays[i, 1] + R[2, 2] * rays[i, 2]
            target = position[y, x]
            a = (target - cx) / fx
            denom = dx - a * dz
            if abs(denom) < 1e-9:
                continue
            s = (a * t[2] - t[0]) / denom
            slope = 0.0
            for _ in range(NEWTON_ITERATIONS):
                u, slope = _projector_u(
                    t[0] + s * dx,
                    t[1] + s * dy,
                    t[2] + s * dz,
                    dx,
                    dy,
                    dz,
                    fx,
                    cx,
                    k1,
                    k2,
                    p1,
                    p2,
                    k3,
                )
                if slope == 0.0:
                    break
                s -= (u - target) / slope
            if s <= 0.0 or slope == 0.0:
                continue
            points[y, x, 0] = t[0] + s * dx
            points[y, x, 1] = t[1] + s * dy
            points[y, x, 2] = t[2] + s * dz
            sensitivity[y, x] = 1.0 / abs(slope)


def triangulate(
    position: np.ndarray,
    valid: np.ndarray,
    camera: CameraModel,
    T_head_cam: np.ndarray,
    projector: CameraModel,
) -> tuple[np.ndarray, np.ndarray]:
    """Points (h, w, 3) float32 head frame and sensitivity (h, w) mm/px for one camera."""
    h, w = position.shape
    points = np.empty((h, w, 3), dtype=np.float32)
    sensitivity = np.empty((h, w), dtype=np.float32)
    R = np.ascontiguousarray(T_head_cam[:3, :3], dtype=np.float64)
    triangulate_columns(
        position,
        valid,
        camera.pixel_grid_rays(),
        R,
        T_head_cam[:3, 3].astype(np.float64),
        projector.fx,
        projector.cx,
        *projector.distortion,
        points,
        sensitivity,
    )
    return points, sensitivity
