"""Where a measurement lands on a flat surface: its footprint, coverage and overlap.

Footprints are rasterised on a :class:`SurfacePatch` at ``step_mm``: coverage, holes and
overlap are measured on that raster.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfacePatch:
    """A rectangle on a plane (a wall section, a ceiling section), any frame, mm.

    ``origin_mm`` (3,) the rectangle's (u, v) = (0, 0) corner; ``u_axis``, ``v_axis`` (3,)
    unit, perpendicular, along its sides; ``normal`` (3,) towards the room (the side the head
    measures from); ``size_mm`` (width along u, height along v).
    """

    origin_mm: np.ndarray
    u_axis: np.ndarray
    v_axis: np.ndarray
    normal: np.ndarray
    size_mm: tuple[float, float]

    def point(self, u_mm: float, v_mm: float) -> np.ndarray:
        """(3,) the patch's point at (u, v) mm."""
        return (
            np.asarray(self.origin_mm)
            + u_mm * np.asarray(self.u_axis)
            + v_mm * np.asarray(self.v_axis)
        )

    def grid(self, step_mm: float) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres of a raster at ``step_mm``: (u, v) (m, 2) mm and points (m, 3)."""
        u = np.arange(step_mm / 2, self.size_mm[0], step_mm)
        v = np.arange(step_mm / 2, self.size_mm[1], step_mm)
        uv = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
        return uv, np.asarray(self.origin_mm) + uv[:, :1] * np.asarray(self.u_axis) + uv[
            :, 1:
        ] * np.asarray(self.v_axis)


@dataclass(frozen=True)
class HeadField:
    """The measured field: ``width_mm`` (head x) by ``height_mm`` (head y) at
    ``working_distance_mm``."""

    width_mm: float
    height_mm: float
    working_distance_mm: float


def footprint(points: np.ndarray, T_frame_head: np.ndarray, field: HeadField) -> np.ndarray:
    """(m,) bool: which ``points`` (m, 3) lie inside the field of the head at ``T_frame_head``.

    Head z runs along the view, x and y across the field: ``width_mm`` x ``height_mm`` at
    ``working_distance_mm``, growing with distance (a pinhole's frustum).
    """
    local = (np.asarray(points) - T_frame_head[:3, 3]) @ T_frame_head[:3, :3]
    scale = np.maximum(local[:, 2], 0.0) / field.working_distance_mm
    return (np.abs(local[:, 0]) <= field.width_mm / 2 * scale) & (
        np.abs(local[:, 1]) <= field.height_mm / 2 * scale
    )


def aim(patch: SurfacePatch, T_frame_head: np.ndarray) -> np.ndarray | None:
    """(u, v) mm where the head's axis meets the patch's plane, or None if it looks away."""
    axis, origin = T_frame_head[:3, 2], T_frame_head[:3, 3]
    along = float(axis @ np.asarray(patch.normal))
    if along >= -1e-9:
        return None
    hit = origin + axis * (
        float((np.asarray(patch.origin_mm) - origin) @ np.asarray(patch.normal)) / along
    )
    offset = hit - np.asarray(patch.origin_mm)
    return np.array([offset @ np.asarray(patch.u_axis), offset @ np.asarray(patch.v_axis)])


def footprints(
    patch: SurfacePatch,
    poses: Sequence[np.ndarray],
    field: HeadField,
    *,
    step_mm: float,
    reach_factor: float = 1.5,
) -> tuple[np.ndarray, np.ndarray]:
    """The raster's (u, v) (m, 2) and each pose's footprint on it (k, m) bool. Only the cells
    within ``reach_factor`` fields of where a pose aims are tested (its footprint lies inside,
    for tilts up to about 40 deg)."""
    uv, points = patch.grid(step_mm)
    counts = (
        len(np.arange(step_mm / 2, patch.size_mm[0], step_mm)),
        len(np.arange(step_mm / 2, patch.size_mm[1], step_mm)),
    )
    out = np.zeros((len(poses), len(uv)), dtype=bool)
    for k, T in enumerate(poses):
        centre = aim(patch, T)
        if centre is None:
            continue
        ranges = [
            np.arange(
                max(0, int((c - reach_factor * size) / step_mm)),
                min(n, int((c + reach_factor * size) / step_mm) + 1),
            )
            for c, size, n in zip(centre, (field.width_mm, field.height_mm), counts, strict=True)
        ]
        near = (
            ranges[1][:, None] * counts[0] + ranges[0][None, :]
        ).ravel()  # the raster is row-major in v
        out[k, near] = footprint(points[near], T, field)
    return uv, out


def overlap(first: np.ndarray, second: np.ndarray) -> float:
    """Shared fraction of two footprints (m,) bool: the intersection over the smaller one."""
    smaller = min(int(first.sum()), int(second.sum()))
    return float((first & second).sum() / smaller) if smaller else 0.0
