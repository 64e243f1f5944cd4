"""A measurement thinned once to the voxels of the pose graph's pair stages (main, detailed and
the data layer), so that each of its edges crops and registers the thinned points instead of
thinning the whole measurement again.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import cast

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud, thinned
from alignment.sequence import cropped, moved

PAIR_VOXELS_MM = (tol.MAIN_VOXEL_MM, tol.DETAILED_VOXEL_MM, tol.DATA_LAYER_VOXEL_MM)
"""The voxel sizes (mm) a pose-graph edge's stages thin to; the initial stage (coarser)
thins the finest of them further."""


@dataclass(frozen=True)
class ThinnedCloud:
    """One measurement as the pair stages see it: ``levels`` maps a voxel size (mm) to the
    measurement thinned to it (:func:`alignment.cloud.thinned`); 0.0 stands for every point.

    Thinning first and cropping after puts the voxel grid where the whole measurement's is
    rather than where each overlap's is; the registration does not depend on it beyond the
    points' noise. Each level keeps the measurement's own point spacing (``spacing_mm``), so
    that search radii widened to the spacing (:func:`alignment.icp.search_radius_mm`) stay
    what they are for the measurement itself."""

    levels: Mapping[float, Cloud]

    @property
    def finest(self) -> Cloud:
        """The level of the smallest voxels."""
        return self.levels[min(self.levels)]

    def moved(self, T: np.ndarray) -> ThinnedCloud:
        """Every level with ``T`` (4, 4) applied (this one itself for the identity: the
        nightly job's edges start there)."""
        return (
            self
            if np.array_equal(T, np.eye(4))
            else ThinnedCloud({v: moved(c, T) for v, c in self.levels.items()})
        )

    def cropped(self, low: np.ndarray, high: np.ndarray) -> ThinnedCloud | None:
        """Every level cut to the box [``low``, ``high``] (mm); None where a level has no
        point there."""
        levels = {v: cropped([c], low, high) for v, c in self.levels.items()}
        return (
            None
            if any(c is None for c in levels.values())
            else ThinnedCloud(cast("dict[float, Cloud]", levels))
        )


def thin(cloud: Cloud, voxels_mm: tuple[float, ...] = PAIR_VOXELS_MM) -> ThinnedCloud:
    """``cloud`` (n points) thinned to each of ``voxels_mm``, each level from the next finer
    one."""
    levels, finer = {}, cloud
    for voxel in sorted(voxels_mm):
        levels[float(voxel)] = finer = thinned(finer, voxel)
    return ThinnedCloud(levels)
