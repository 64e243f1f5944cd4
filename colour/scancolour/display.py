"""Display colour: averaging between overlapping measurements, for viewing only. The average
is not a measurement: it is returned as a :class:`DisplayColour`, never as a plain array, and
nothing in scancell writes it into a measurement's data or its PLY file.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

DISPLAY_ONLY_NOTE = "display only: averaged between measurements, not documentary colour"


@dataclass(frozen=True)
class DisplayColour:
    """Per measurement, CIELab (n_i, 3) float32 averaged over every measurement's points
    within ``radius_mm`` (read-only arrays). ``note`` says what it is; keep it with any
    export.

    The same surface point measured twice gets two slightly different colours (camera noise,
    other lights kept); a viewer may show their average so that seams between measurements
    do not distract. It mixes points of several measurements: documentary colour is the
    per-measurement CIELab of :mod:`scancolour.point_colour_reference`."""

    lab: tuple[np.ndarray, ...]
    radius_mm: float
    note: str = DISPLAY_ONLY_NOTE


def _read_only(values: np.ndarray) -> np.ndarray:
    values.flags.writeable = False
    return values


def display_colour(
    points: Sequence[np.ndarray], lab: Sequence[np.ndarray], *, radius_mm: float
) -> DisplayColour:
    """Average each point's CIELab with every measured point within ``radius_mm`` of it,
    in any of the measurements.

    points: per measurement (n_i, 3) float, one common frame (room), mm; lab: per
    measurement (n_i, 3) CIELab, NaN where a point has no colour (left out of the
    averages; a point with no coloured neighbour stays NaN). Inputs are not modified.
    """
    if len(points) != len(lab) or any(
        np.shape(p) != np.shape(c) or np.shape(p)[1:] != (3,)
        for p, c in zip(points, lab, strict=True)
    ):
        raise ValueError(
            "points and lab must be matching lists of (n, 3) arrays, one pair per measurement"
        )
    if not radius_mm > 0:
        raise ValueError(f"radius_mm must be > 0, got {radius_mm}")
    all_points = np.concatenate([np.asarray(p, dtype=np.float64) for p in points])
    all_lab = np.concatenate([np.asarray(c, dtype=np.float64) for c in lab])
    coloured = np.isfinite(all_lab).all(axis=1)
    tree = cKDTree(all_points[coloured])
    sums, counts = _neighbour_sums(tree, all_points, all_lab[coloured], radius_mm)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = (sums / counts[:, None]).astype(np.float32)
    splits = np.cumsum([len(p) for p in points])[:-1]
    return DisplayColour(tuple(_read_only(m) for m in np.split(mean, splits)), float(radius_mm))


def _neighbour_sums(
    tree: cKDTree, queries: np.ndarray, values: np.ndarray, radius_mm: float
) -> tuple[np.ndarray, np.ndarray]:
    """Sums of ``values`` (m, 3) and counts of the tree's points within ``radius_mm`` of
    each query (n, 3), through the sparse neighbour matrix."""
    near = (
        cKDTree(queries).sparse_distance_matrix(tree, radius_mm, output_type="coo_matrix").tocsr()
    )
    near.data[:] = 1.0
    return near @ values, np.asarray(near.sum(axis=1)).ravel()
