"""A measurement's points as alignment takes them (:class:`Cloud`: points, normals, texture
feature, spacing; millimetres), their bounding boxes, thinned to voxels, and handed to Open3D."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree


class Box(NamedTuple):
    """An axis-aligned box: ``low`` (k,) and ``high`` (k,), edges included."""

    low: np.ndarray
    high: np.ndarray


def bounds(points: np.ndarray) -> Box:
    """(low (k,), high (k,)): the smallest and largest coordinate of ``points`` (n, k) along
    each axis. Column by column: numpy reduces an (n, 3) array along its rows far slower than
    each of its columns, and the alignment crops every pair with these boxes."""
    columns = [points[:, k] for k in range(points.shape[1])]
    return Box(np.array([c.min() for c in columns]), np.array([c.max() for c in columns]))


def inside(points: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """(n,) bool: which of ``points`` (n, k) lie in the box [``low``, ``high``] (both (k,),
    edges included); column by column, as :func:`bounds`."""
    within = np.ones(len(points), dtype=bool)
    for k in range(points.shape[1]):
        column = points[:, k]
        within &= (column >= low[k]) & (column <= high[k])
    return within


@dataclass(frozen=True)
class Cloud:
    """A measurement's points to align: ``points`` (n, 3) float64 mm, ``normals`` (n, 3) unit,
    ``feature`` (n,) float in [0, 1] (the data layer's texture feature) or None, and
    ``spacing_mm``, the typical distance between neighbouring points (estimated from the
    points when not given). Arrays are read-only copies."""

    points: np.ndarray
    normals: np.ndarray
    feature: np.ndarray | None = None
    spacing_mm: float | None = None

    def __post_init__(self) -> None:
        for name in ("points", "normals", "feature"):
            value = getattr(self, name)
            if value is None:
                continue
            value = np.array(value, dtype=np.float64)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if (
            self.points.shape != self.normals.shape
            or self.points.ndim != 2
            or self.points.shape[1] != 3
        ):
            raise ValueError(
                "points and normals must both be (n, 3), "
                f"got {self.points.shape} and {self.normals.shape}"
            )
        if self.feature is not None and self.feature.shape != (len(self.points),):
            raise ValueError(f"feature must be ({len(self.points)},), got {self.feature.shape}")
        if self.spacing_mm is None and len(self.points) > 1:
            object.__setattr__(self, "spacing_mm", estimate_spacing_mm(self.points))


def estimate_spacing_mm(points: np.ndarray) -> float:
    """The median distance (mm) from a point to its nearest neighbour, over up to 2,000 points
    of ``points`` (n, 3) (a seeded sample)."""
    sample = np.random.default_rng(0).choice(len(points), min(len(points), 2000), replace=False)
    distances, _ = cKDTree(points).query(points[sample], k=2)
    return float(np.median(distances[:, 1]))


def to_open3d(
    cloud: Cloud, voxel_mm: float | None, max_points: int | None = None
) -> o3d.geometry.PointCloud:
    """``cloud`` as an Open3D cloud, thinned to ``voxel_mm`` voxels (None: every point;
    :func:`thinned`) and then to at most ``max_points`` (a seeded random subset); the feature
    rides in all three colour channels (docs/library-traps.md)."""
    cloud = thinned(cloud, voxel_mm) if voxel_mm else cloud
    keep: slice | np.ndarray = slice(None)
    if max_points is not None and len(cloud.points) > max_points:
        keep = np.sort(
            np.random.default_rng(0).choice(len(cloud.points), max_points, replace=False)
        )
    result = o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(np.array(cloud.points[keep]))
    )  # Open3D takes writable buffers only
    result.normals = o3d.utility.Vector3dVector(np.array(cloud.normals[keep]))
    if cloud.feature is not None:
        result.colors = o3d.utility.Vector3dVector(
            np.repeat(cloud.feature[keep][:, None], 3, axis=1)
        )
    return result


def thinned(cloud: Cloud, voxel_mm: float) -> Cloud:
    """``cloud`` thinned to ``voxel_mm`` voxels (or its spacing, if coarser; the grid starts at
    its lowest corner): points, unit normals and feature averaged per voxel; the spacing stays
    the cloud's. (numpy, column by column: several times faster than Open3D's
    voxel_down_sample.)"""
    voxel = max(voxel_mm, cloud.spacing_mm or 0.0)
    low = bounds(cloud.points).low
    cells = [
        np.floor((cloud.points[:, k] - low[k]) / voxel).astype(np.int64) for k in range(3)
    ]  # column by column: no (n, 3) temporaries
    size = [int(c.max()) + 1 for c in cells]
    _, which, count = np.unique(
        (cells[0] * size[1] + cells[1]) * size[2] + cells[2],
        return_inverse=True,
        return_counts=True,
    )

    def mean(values: np.ndarray) -> np.ndarray:
        return np.bincount(which, values, len(count)) / count

    points, normals = np.empty((len(count), 3)), np.empty((len(count), 3))
    for k in range(3):
        points[:, k], normals[:, k] = mean(cloud.points[:, k]), mean(cloud.normals[:, k])
    feature = mean(cloud.feature) if cloud.feature is not None else None
    length = np.sqrt(normals[:, 0] ** 2 + normals[:, 1] ** 2 + normals[:, 2] ** 2)[:, None]
    length = np.maximum(length, 1e-12)  # opposite normals in one voxel cancel: no direction
    return Cloud(points, normals / length, feature, cloud.spacing_mm)
