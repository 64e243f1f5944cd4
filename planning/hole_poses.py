"""Manual poses proposed for the holes coverage left, as an operator would click them.

A hole that was in a measurement's field gets a tilted pose (looking again the same way would
not help), one outside every field a straight pose; every proposal is checked like any pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planning.coverage import Coverage, Hole
from planning.footprint import HeadField, SurfacePatch, footprint
from planning.manual_pose import manual_pose
from planning.safety import CheckedPose, PoseRejected
from planning.view_plan import StationContext

TILTS_DEG = ((20.0, 0.0), (-20.0, 0.0), (0.0, 20.0), (0.0, -20.0), (15.0, 15.0), (-15.0, -15.0))
"""Tilts tried, in turn, for a hole that was in view (about the head's x, then y; the head's
x lies along the patch's u). A hole longer along v than along u (a shadow beside a vertical
step) tries the tilts about y first: those look across the step (:func:`tilts_for`)."""
MIN_HOLE_MM2 = 25.0
"""Holes smaller than this (5 x 5 mm) get no pose of their own."""


@dataclass(frozen=True)
class HoleProposal:
    """A hole and the checked pose proposed for it (None with ``reason`` where none can be
    done), the tilt used and whether the hole had been in view."""

    hole: Hole
    pose: CheckedPose | None
    tilt_deg: tuple[float, float]
    seen_before: bool
    reason: str = ""


def tilts_for(hole: Hole) -> tuple[tuple[float, float], ...]:
    """:data:`TILTS_DEG` in the order to try for ``hole``: across its long side first."""
    u0, u1, v0, v1 = hole.box_mm
    if v1 - v0 <= u1 - u0:
        return TILTS_DEG
    return tuple(t for t in TILTS_DEG if t[0] == 0.0) + tuple(t for t in TILTS_DEG if t[0] != 0.0)


def _propose(
    hole: Hole, patch: SurfacePatch, context: StationContext, field: HeadField, seen: bool
) -> HoleProposal:
    point = patch.point(*hole.centre_mm)
    refusals = []
    for tilt in tilts_for(hole) if seen else ((0.0, 0.0),):
        try:
            pose = manual_pose(
                point, patch.normal, context, field, tilt_deg=tilt, along=patch.u_axis, label="hole"
            )
            return HoleProposal(hole, pose, tilt, seen)
        except PoseRejected as refusal:
            refusals.append(str(refusal))
    return HoleProposal(hole, None, (0.0, 0.0), seen, "; ".join(refusals))


def propose_hole_poses(
    coverage: Coverage,
    patch: SurfacePatch,
    measured_T_heads: Sequence[np.ndarray],
    context: StationContext,
    field: HeadField,
    *,
    limit: int | None = None,
    min_area_mm2: float | None = None,
) -> list[HoleProposal]:
    """Proposals for the holes of ``coverage`` (on ``patch``) of at least ``min_area_mm2``
    (default MIN_HOLE_MM2), largest first, at most ``limit``; ``measured_T_heads``: the head
    poses (the patch's frame) of the measurements taken, to tell a hole that was in view from
    one that was not.

    Each hole (largest first, from :func:`planning.coverage.measured_coverage`) gets a pose
    aimed at its centre. A hole that lay inside a measurement's field was seen and not
    measured: relief hid it (a shadow, an undercut) or gloss blinded it, so looking again the
    same way would not help, and the proposal is tilted (the first of :data:`TILTS_DEG` that
    passes its check). A hole outside every field gets a straight pose. A hole that no pose
    can reach is listed with why (``HoleProposal.reason``).
    """
    least = MIN_HOLE_MM2 if min_area_mm2 is None else min_area_mm2
    holes = [h for h in coverage.holes if h.area_mm2 >= least][:limit]
    proposals = []
    for hole in holes:
        centre = patch.point(*hole.centre_mm)[None, :]
        seen = any(bool(footprint(centre, T, field)[0]) for T in measured_T_heads)
        proposals.append(_propose(hole, patch, context, field, seen))
    return proposals
