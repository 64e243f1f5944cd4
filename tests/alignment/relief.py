"""Synthetic carved relief for the alignment tests: Gaussian bosses on a plane, measured on
a 0.3 mm grid with 0.01 mm noise; a flat lacquered panel painted with discs; and rigid
misalignments of the arm's size."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from alignment.cloud import Cloud

BOSSES = np.random.default_rng(3).uniform([0, 0, 1.0, 4.0], [420, 120, 4.0, 12.0], (70, 4))
"""(x, y, height, width) mm of the relief's bosses."""


def relief(
    x0: float,
    x1: float,
    *,
    step_mm: float = 0.3,
    noise_mm: float = 0.01,
    seed: int = 0,
    flat: bool = False,
) -> Cloud:
    """Points of z = f(x, y) over [x0, x1] x [0, 120] mm with analytic normals."""
    x, y = np.meshgrid(np.arange(x0, x1, step_mm), np.arange(0.0, 120.0, step_mm))
    x, y = x.ravel(), y.ravel()
    z, dzdx, dzdy = np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)
    for bx, by, height, width in [] if flat else BOSSES:
        g = height * np.exp(-((x - bx) ** 2 + (y - by) ** 2) / (2 * width**2))
        z, dzdx, dzdy = z + g, dzdx - g * (x - bx) / width**2, dzdy - g * (y - by) / width**2
    normals = np.column_stack([-dzdx, -dzdy, np.ones_like(x)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    z = z + np.random.default_rng(seed).normal(0.0, noise_mm, len(z))
    return Cloud(np.column_stack([x, y, z]), normals, spacing_mm=step_mm)


PAINTED_DISCS = np.random.default_rng(11).uniform([0, 0, 1.5, 0], [90, 40, 5.0, 3], (60, 4))
"""(x, y, radius, paint) of painted discs on the black lacquer of :func:`painted_panel`."""
PAINTS = np.array([[45.0, 60.0, 40.0], [60.0, -20.0, 60.0], [50.0, 50.0, -45.0]])
"""CIELab of vermilion, a green, a blue, on lacquer of L* 25."""


def painted_panel(
    x0: float, x1: float, *, step_mm: float = 0.15, seed: int = 0, normal_scatter_rad: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A flat lacquered panel z = 0 (0.01 mm noise) over [x0, x1] x [0, 40] mm painted with
    :data:`PAINTED_DISCS`, measured on a pixel grid of ``step_mm``: (points (n, 3), normals
    (n, 3), CIELab (n, 3), pixel (n, 2) (x, y)). ``normal_scatter_rad``: the normals' scatter,
    as measured normals have (exact normals make Open3D's point-to-plane system singular)."""
    gx, gy = np.meshgrid(np.arange(round((x1 - x0) / step_mm)), np.arange(round(40.0 / step_mm)))
    x, y = x0 + gx.ravel() * step_mm, gy.ravel() * step_mm
    lab = np.tile([25.0, 2.0, 1.0], (len(x), 1))
    for cx, cy, radius, paint in PAINTED_DISCS:
        lab[(x - cx) ** 2 + (y - cy) ** 2 < radius**2] = PAINTS[int(paint)]
    rng = np.random.default_rng(seed)
    normals = np.column_stack([rng.normal(0.0, normal_scatter_rad, (len(x), 2)), np.ones(len(x))])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    pixel = np.column_stack([gx.ravel(), gy.ravel()]).astype(np.uint16)
    return np.column_stack([x, y, rng.normal(0.0, 0.01, len(x))]), normals, lab, pixel


def misalignment(seed: int, *, shift_mm: float = 1.2, angle_deg: float = 0.5) -> np.ndarray:
    """A rigid transform (4, 4) of ``shift_mm`` and ``angle_deg`` about random axes."""
    rng = np.random.default_rng(seed)
    axis, direction = rng.normal(size=3), rng.normal(size=3)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(
        np.radians(angle_deg) * axis / np.linalg.norm(axis)
    ).as_matrix()
    T[:3, 3] = shift_mm * direction / np.linalg.norm(direction)
    return T


def rms_error_mm(T_estimate: np.ndarray, T_true: np.ndarray, points: np.ndarray) -> float:
    """RMS distance (mm) of ``points`` moved by ``T_estimate @ T_true`` from where they were."""
    T = T_estimate @ T_true
    return float(np.sqrt(np.mean(np.sum((points @ T[:3, :3].T + T[:3, 3] - points) ** 2, axis=1))))
