"""Planning one station: its automatic poses checked and ordered, with what they will cover
and how long they take (:mod:`planning.view_plan` says where they go)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from planning.footprint import HeadField, SurfacePatch, footprints, overlap
from planning.safety import CheckedPose, PoseRejected
from planning.view_plan import (
    PlanSettings,
    StationContext,
    assigned_window,
    check_spot,
    grid_spots,
    reach_grid,
    row_counts,
)


@dataclass(frozen=True)
class StationPlan:
    """The poses to take, in order, with their aims ``spots_mm`` (k, 2) (u, v on the patch);
    ``assigned_mm`` (u0, u1, v0, v1) the window this station covers, by a grid of
    ``grid_shape`` (columns, rows), ``row_counts`` poses in each row (a row may hold one more,
    :func:`planning.view_plan.row_counts`), in serpentine order; ``refused`` why each
    planned pose that failed its check did; the expected ``coverage`` of the window, the least
    ``neighbour_overlap`` of grid neighbours, and the estimated ``duration_s``."""

    poses: tuple[CheckedPose, ...]
    spots_mm: np.ndarray
    assigned_mm: tuple[float, float, float, float]
    grid_shape: tuple[int, int]
    row_counts: tuple[int, ...]
    refused: tuple[str, ...]
    coverage: float
    neighbour_overlap: float
    duration_s: float
    reach: np.ndarray = field(repr=False)
    """(rows, columns) bool: the reach grid (spots every ``reach_step_mm``, edges included)."""
    covered: np.ndarray = field(repr=False)
    """(m,) bool: the cells of the patch's raster (``SurfacePatch.grid(raster_mm)``) the poses
    measure."""


def move_s(start_rad: np.ndarray, end_rad: np.ndarray, settings: PlanSettings) -> float:
    """A joint move's time: the slowest joint at ``speed_fraction`` of its top speed, plus
    settling."""
    travel = float(
        np.max(
            np.abs(np.asarray(end_rad) - np.asarray(start_rad))
            / np.asarray(settings.joint_speed_rad_s)
        )
    )
    return travel / settings.speed_fraction + settings.settle_s if travel > 0 else 0.0


def grid_neighbours(counts: Sequence[int]) -> list[tuple[int, int]]:
    """Index pairs of neighbouring poses of a grid with ``counts[j]`` poses in row j, in
    serpentine order: along a row, and between rows each pose with the nearest of the
    next row (by its place along the row) and back."""
    starts = np.concatenate([[0], np.cumsum(counts)]).astype(int)

    def index(i: int, j: int) -> int:
        return int(starts[j] + (i if j % 2 == 0 else counts[j] - 1 - i))

    def nearest(i: int, j: int, k: int) -> int:
        return int(round(i * (counts[k] - 1) / (counts[j] - 1))) if counts[j] > 1 else 0

    pairs = {
        (index(i, j), index(i + 1, j)) for j in range(len(counts)) for i in range(counts[j] - 1)
    }
    for j in range(len(counts) - 1):
        pairs |= {(index(i, j), index(nearest(i, j, j + 1), j + 1)) for i in range(counts[j])}
        pairs |= {(index(nearest(i, j + 1, j), j), index(i, j + 1)) for i in range(counts[j + 1])}
    return sorted(pairs)


def _checked(
    patch: SurfacePatch,
    spots: np.ndarray,
    context: StationContext,
    field_: HeadField,
    start_joints_rad: np.ndarray | None,
) -> tuple[list[CheckedPose | None], list[str]]:
    """Each spot's checked pose (None where refused) and the refusals, in order; each pose is
    checked with the previous one's joints as reference, so that the arm never swaps
    configuration between neighbours."""
    poses: list[CheckedPose | None] = []
    refused: list[str] = []
    reference = start_joints_rad
    for k, (u, v) in enumerate(spots):
        try:
            pose = check_spot(
                patch, u, v, context, field_, reference_joints_rad=reference, label=f"pose {k + 1}"
            )
        except PoseRejected as refusal:
            poses.append(None)
            refused.append(str(refusal))
            continue
        poses.append(pose)
        reference = pose.joints_rad
    return poses, refused


def plan_station(
    patch: SurfacePatch,
    field_: HeadField,
    context: StationContext,
    *,
    start_joints_rad: np.ndarray | None = None,
    settings: PlanSettings = PlanSettings(),
    share_mm: tuple[float, float, float, float] | None = None,
    reach: np.ndarray | None = None,
) -> StationPlan:
    """The automatic poses of the station whose arm ``context`` describes, facing ``patch``
    (within ``share_mm``, its share of the patch; ``reach``: its reach grid if already made).
    A grid topped up to the budget (:func:`planning.view_plan.row_counts`) is kept only if its
    neighbours, as checked, still overlap by ``min_overlap``; else the regular grid is."""
    reach = reach_grid(patch, context, field_, settings.reach_step_mm) if reach is None else reach
    window, shape = assigned_window(patch, reach, field_, settings, share_mm)
    counts = row_counts(shape, settings.max_poses)
    plan = _layout(patch, field_, context, window, shape, counts, reach, start_joints_rad, settings)
    if len(set(counts)) > 1 and plan.neighbour_overlap < settings.min_overlap:
        plan = _layout(
            patch,
            field_,
            context,
            window,
            shape,
            (shape[0],) * shape[1],
            reach,
            start_joints_rad,
            settings,
        )
    return plan


def _layout(
    patch: SurfacePatch,
    field_: HeadField,
    context: StationContext,
    window: tuple[float, ...],
    shape: tuple[int, int],
    counts: tuple[int, ...],
    reach: np.ndarray,
    start_joints_rad: np.ndarray | None,
    settings: PlanSettings,
) -> StationPlan:
    """The plan of one grid layout: poses checked in order, their footprints, coverage,
    overlap, duration."""
    spots = grid_spots(window, field_, counts)
    poses, refused = _checked(patch, spots, context, field_, start_joints_rad)
    T_base_heads = [p.T_base_flange @ context.T_flange_head for p in poses if p is not None]
    uv, prints = footprints(patch, T_base_heads, field_, step_mm=settings.raster_mm)
    inside = (
        (uv[:, 0] >= window[0])
        & (uv[:, 0] <= window[1])
        & (uv[:, 1] >= window[2])
        & (uv[:, 1] <= window[3])
    )
    kept = np.cumsum([p is not None for p in poses]) - 1
    pairs = [
        (kept[a], kept[b])
        for a, b in grid_neighbours(counts)
        if poses[a] is not None and poses[b] is not None
    ]
    joints = [start_joints_rad] + [p.joints_rad for p in poses if p is not None]
    duration = (
        sum(
            move_s(a, cast(np.ndarray, b), settings)  # only the start can be None
            for a, b in zip(joints[:-1], joints[1:], strict=True)
            if a is not None
        )
        + settings.measurement_s * len(T_base_heads)
    )
    return StationPlan(
        tuple(p for p in poses if p is not None),
        spots[[p is not None for p in poses]],
        cast("tuple[float, float, float, float]", tuple(window)),
        shape,
        counts,
        tuple(refused),
        float(prints[:, inside].any(axis=0).mean()) if len(prints) else 0.0,
        min((overlap(prints[a], prints[b]) for a, b in pairs), default=0.0),
        float(duration),
        reach,
        cast(np.ndarray, prints.any(axis=0)),
    )
