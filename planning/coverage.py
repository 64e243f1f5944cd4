"""Coverage from what was actually measured: the fraction of a section's area that at least
one valid measurement has points on, and the holes left (connected uncovered areas), on a
raster of the section (:class:`planning.footprint.SurfacePatch`, any frame, mm).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from planning.footprint import SurfacePatch


@dataclass(frozen=True)
class Hole:
    """A connected uncovered area: its centroid (u, v) mm, area mm², and bounding box
    (u0, u1, v0, v1) mm."""

    centre_mm: tuple[float, float]
    area_mm2: float
    box_mm: tuple[float, float, float, float]


@dataclass(frozen=True)
class Coverage:
    """``fraction`` of the window's cells with points; ``holes`` largest first; ``covered``
    (rows, columns) bool raster of the whole patch at ``step_mm`` (row j, column i: the cell
    whose centre is ((i + 0.5) step, (j + 0.5) step))."""

    fraction: float
    holes: tuple[Hole, ...]
    covered: np.ndarray
    step_mm: float


def covered_cells(
    patch: SurfacePatch, clouds: Sequence[np.ndarray], *, step_mm: float, max_offset_mm: float
) -> np.ndarray:
    """(rows, columns) bool: cells of the patch's raster holding a point of any cloud (each
    (n, 3) mm, the patch's frame) that lies within ``max_offset_mm`` of its plane (relief)."""
    shape = (int(np.ceil(patch.size_mm[1] / step_mm)), int(np.ceil(patch.size_mm[0] / step_mm)))
    covered = np.zeros(shape, dtype=bool)
    axes = np.stack([patch.u_axis, patch.v_axis, patch.normal]).astype(np.float64)
    for cloud in clouds:
        local = (np.asarray(cloud, dtype=np.float64) - np.asarray(patch.origin_mm)) @ axes.T
        near = np.abs(local[:, 2]) <= max_offset_mm
        i, j = (
            np.floor(local[near, 0] / step_mm).astype(np.int64),
            np.floor(local[near, 1] / step_mm).astype(np.int64),
        )
        inside = (i >= 0) & (i < shape[1]) & (j >= 0) & (j < shape[0])
        covered[j[inside], i[inside]] = True
    return covered


def measured_coverage(
    patch: SurfacePatch,
    clouds: Sequence[np.ndarray],
    *,
    window_mm: tuple[float, float, float, float] | None = None,
    step_mm: float = 2.0,
    max_offset_mm: float = 50.0,
    split_mm: tuple[float, float] | None = None,
) -> Coverage:
    """Coverage of ``window_mm`` (u0, u1, v0, v1; default the whole patch) by ``clouds``
    (measurements' valid points, (n, 3) mm each, the patch's frame), and its holes; with
    ``split_mm`` (du, dv), a hole larger than that (a network of thin gaps along relief) is
    cut into pieces of at most that size, each a hole of its own, so that one view can
    take each."""
    covered = covered_cells(patch, clouds, step_mm=step_mm, max_offset_mm=max_offset_mm)
    u0, u1, v0, v1 = (
        window_mm if window_mm is not None else (0.0, patch.size_mm[0], 0.0, patch.size_mm[1])
    )
    centres_u = (np.arange(covered.shape[1]) + 0.5) * step_mm
    centres_v = (np.arange(covered.shape[0]) + 0.5) * step_mm
    assigned = ((centres_v >= v0) & (centres_v <= v1))[:, None] & (
        (centres_u >= u0) & (centres_u <= u1)
    )[None, :]
    labels, count = ndimage.label(assigned & ~covered)
    holes = []
    for k, found in enumerate(ndimage.find_objects(labels), start=1):
        rows, columns = np.nonzero(labels[found] == k)
        rows, columns = rows + found[0].start, columns + found[1].start
        for piece_rows, piece_columns in _pieces(rows, columns, step_mm, split_mm):
            holes.append(_hole(piece_rows, piece_columns, centres_u, centres_v, step_mm))
    fraction = float(covered[assigned].mean()) if assigned.any() else 0.0
    return Coverage(fraction, tuple(sorted(holes, key=lambda h: -h.area_mm2)), covered, step_mm)


def _pieces(
    rows: np.ndarray, columns: np.ndarray, step_mm: float, split_mm: tuple[float, float] | None
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """The cells of one hole, whole or cut by a grid of ``split_mm`` tiles from its corner."""
    if split_mm is None:
        yield rows, columns
        return
    tiles = np.stack(
        [
            (columns - columns.min()) * step_mm // split_mm[0],
            (rows - rows.min()) * step_mm // split_mm[1],
        ],
        axis=1,
    )
    for tile in np.unique(tiles, axis=0):
        inside = np.all(tiles == tile, axis=1)
        yield rows[inside], columns[inside]


def _hole(
    rows: np.ndarray,
    columns: np.ndarray,
    centres_u: np.ndarray,
    centres_v: np.ndarray,
    step_mm: float,
) -> Hole:
    """The hole made of the raster cells at ``rows``, ``columns`` (equal length)."""
    return Hole(
        (float(centres_u[columns].mean()), float(centres_v[rows].mean())),
        float(len(rows) * step_mm**2),
        (
            float(columns.min() * step_mm),
            float((columns.max() + 1) * step_mm),
            float(rows.min() * step_mm),
            float((rows.max() + 1) * step_mm),
        ),
    )
