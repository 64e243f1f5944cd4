"""Aligning a sequence of measurements one by one against what is already aligned.

The first measurement (the anchor) stays where the cell put it. Each next one, in the order
given (a station's serpentine order: each overlaps the one before), is aligned
(:func:`alignment.icp.align`) against the already aligned measurements that overlap it,
cropped to its bounding box, so that the target stays the size of one field however long
the sequence. Corrections are room-frame transforms ``T_aligned_believed`` per measurement.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from alignment import tolerances as tol
from alignment.icp import AlignmentResult, Cloud, align

logger = logging.getLogger("scancell.alignment")


@dataclass(frozen=True)
class SequenceResult:
    """Per measurement: the correction (4, 4) to apply to its believed pose (identity for the
    anchor) and its alignment's result (None for the anchor)."""

    corrections: tuple[np.ndarray, ...]
    results: tuple[AlignmentResult | None, ...]

    @property
    def flagged(self) -> dict[int, str]:
        """Index -> why, for every measurement whose alignment should be looked at."""
        return {k: r.flagged for k, r in enumerate(self.results) if r is not None and r.flagged}


def moved(cloud: Cloud, T: np.ndarray) -> Cloud:
    """``cloud`` with ``T`` (4, 4) applied (points and normals; the feature travels along)."""
    return Cloud(cloud.points @ T[:3, :3].T + T[:3, 3], cloud.normals @ T[:3, :3].T, cloud.feature)


def _cropped(clouds: Sequence[Cloud], low: np.ndarray, high: np.ndarray) -> Cloud | None:
    """The points of ``clouds`` inside the box [low, high] (mm), as one cloud (None if none)."""
    parts = [(c, np.all((c.points >= low) & (c.points <= high), axis=1)) for c in clouds]
    parts = [(c, inside) for c, inside in parts if inside.any()]
    if not parts:
        return None
    feature = None if any(c.feature is None for c, _ in parts) else np.concatenate([c.feature[i] for c, i in parts])
    return Cloud(np.concatenate([c.points[i] for c, i in parts]), np.concatenate([c.normals[i] for c, i in parts]), feature)


def align_sequence(clouds: Sequence[Cloud], *, progress: Callable[[int, int, str], None] | None = None) -> SequenceResult:
    """Align ``clouds`` (room frame, as believed) in order, each against those before it."""
    if not clouds:
        raise ValueError("a sequence to align needs at least one measurement")
    corrections, results, aligned = [np.eye(4)], [None], [clouds[0]]
    for k, cloud in enumerate(clouds[1:], start=1):
        margin = tol.INITIAL_DISTANCE_MM
        target = _cropped(aligned, cloud.points.min(axis=0) - margin, cloud.points.max(axis=0) + margin)
        if target is None:
            results.append(AlignmentResult(np.eye(4), 0.0, float("inf"), False, "none", (),
                                           "overlaps nothing aligned before it: left where the cell put it"))
            corrections.append(np.eye(4))
            aligned.append(cloud)
            logger.warning("measurement %d overlaps nothing aligned before it: left where the cell put it", k)
            continue
        result = align(cloud, target)
        corrections.append(result.T_target_source)
        results.append(result)
        aligned.append(moved(cloud, result.T_target_source))
        if progress:
            progress(k, len(clouds) - 1, f"measurement {k + 1}: {result.rmse_mm * 1000:.0f} um RMS" + (f", {result.flagged}" if result.flagged else ""))
    return SequenceResult(tuple(corrections), tuple(results))
