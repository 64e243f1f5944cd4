"""Aligning a sequence of measurements one by one against what is already aligned; the first
(the anchor) stays where the cell put it. Corrections are room-frame transforms
``T_aligned_believed`` (4, 4) per measurement.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud, bounds, inside
from alignment.icp import align
from alignment.results import AlignmentResult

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
    return Cloud(
        cloud.points @ T[:3, :3].T + T[:3, 3],
        cloud.normals @ T[:3, :3].T,
        cloud.feature,
        cloud.spacing_mm,
    )


def cropped(clouds: Sequence[Cloud], low: np.ndarray, high: np.ndarray) -> Cloud | None:
    """The points of ``clouds`` inside the box [low, high] (mm), as one cloud (None if none)."""
    parts = [(c, inside(c.points, low, high)) for c in clouds]
    parts = [(c, within) for c, within in parts if within.any()]
    if not parts:
        return None
    feature = (
        None
        if any(c.feature is None for c, _ in parts)
        else np.concatenate([cast(np.ndarray, c.feature)[i] for c, i in parts])
    )
    spacing = max(c.spacing_mm or 0.0 for c, _ in parts) or None
    return Cloud(
        np.concatenate([c.points[i] for c, i in parts]),
        np.concatenate([c.normals[i] for c, i in parts]),
        feature,
        spacing,
    )


def align_sequence(
    clouds: Sequence[Cloud], *, progress: Callable[[int, int, str], None] | None = None
) -> SequenceResult:
    """Align ``clouds`` (room frame, as believed) in order, each against those before it; the
    first is the anchor. A flagged alignment is recorded but not applied: that measurement
    stays where the cell put it (its correction is the identity) until an operator has looked.

    Each next one, in the order given (a station's serpentine order: each overlaps the one
    before), is aligned (:func:`align_to`) against the already aligned measurements that
    overlap it, cropped to its bounding box, so that the target stays the size of one field
    however long the sequence."""
    if not clouds:
        raise ValueError("a sequence to align needs at least one measurement")
    rest = attach_each(clouds[1:], [clouds[0]], progress=progress)
    return SequenceResult((np.eye(4), *rest.corrections), (None, *rest.results))


def attach_each(
    clouds: Sequence[Cloud],
    aligned: Sequence[Cloud],
    *,
    progress: Callable[[int, int, str], None] | None = None,
) -> SequenceResult:
    """Attach ``clouds`` one by one to ``aligned`` (already in place) and to those attached
    before them (as manual measurements join their aligned automatic node). Flagged results
    are recorded, not applied."""
    aligned, corrections, results = list(aligned), [], []
    for k, cloud in enumerate(clouds):
        result = align_to(cloud, aligned)
        correction = np.eye(4) if result.flagged else result.T_target_source
        corrections.append(correction)
        results.append(result)
        aligned.append(moved(cloud, correction))
        if progress:
            progress(
                k + 1,
                len(clouds),
                f"{result.rmse_mm * 1000:.0f} um RMS"
                + (f", {result.flagged}" if result.flagged else ""),
            )
    return SequenceResult(tuple(corrections), tuple(results))


def merged(clouds: Sequence[Cloud]) -> Cloud:
    """``clouds`` as one cloud (their spacing the largest of theirs)."""
    feature = (
        None
        if any(c.feature is None for c in clouds)
        else np.concatenate([c.feature for c in clouds])
    )
    return Cloud(
        np.concatenate([c.points for c in clouds]),
        np.concatenate([c.normals for c in clouds]),
        feature,
        max(c.spacing_mm or 0.0 for c in clouds) or None,
    )


def _inner_box(points: np.ndarray, margin_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """The points' bounding box less ``margin_mm`` along every axis it spans widely (more
    than four margins); along the surface's normal (the relief's depth) it grows by
    ``margin_mm`` instead, so that a flat measurement left off the wall by the arm still
    finds its overlap."""
    low, high = bounds(points)
    shrink = np.where(high - low > 4 * margin_mm, margin_mm, -margin_mm)
    return low + shrink, high - shrink


def target_box(cloud: Cloud) -> tuple[np.ndarray, np.ndarray]:
    """The box (low (3,), high (3,), mm) around ``cloud`` where a target's points may match it:
    its bounding box grown by the initial stage's radius."""
    margin = tol.INITIAL_DISTANCE_MM
    low, high = bounds(cloud.points)
    return low - margin, high + margin


def source_box(target: Cloud) -> tuple[np.ndarray, np.ndarray]:
    """The box (low (3,), high (3,), mm) a source's points must lie in to take part against
    ``target`` (already cut to the source's :func:`target_box`): inside it by the main stage's
    radius."""
    return _inner_box(target.points, tol.MAIN_DISTANCE_MM)


def overlap_of(cloud: Cloud, aligned: Sequence[Cloud]) -> tuple[Cloud | None, Cloud | None]:
    """(``cloud``'s points inside the target by the main stage's radius, the target: the
    points of ``aligned`` near ``cloud``); None where there are none."""
    target = cropped(aligned, *target_box(cloud))
    source = None if target is None else cropped([cloud], *source_box(target))
    return source, target


def align_to(cloud: Cloud, aligned: Sequence[Cloud]) -> AlignmentResult:
    """``cloud`` aligned to the part of ``aligned`` near it, with only its own points that lie
    inside that part by the main stage's radius: points beyond the target's edge would
    otherwise find false partners along it and pull the source sideways, iteration after
    iteration (one slid far along a moulding). A wider margin (the initial stage's) costs the
    overlap leverage (docs/decisions/0015)."""
    source, target = overlap_of(cloud, aligned)
    if target is None or source is None:
        return AlignmentResult(
            np.eye(4), 0.0, float("inf"), False, "none", (), "overlaps nothing aligned before it"
        )
    return align(source, target)
