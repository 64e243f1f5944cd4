"""Where the automatic poses of one station go (a platform position and a lift height).

Robot base frame, mm. A grid of fields covers the window of the section (a
:class:`planning.footprint.SurfacePatch`) around its part in reach, in serpentine order.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from planning.footprint import HeadField, SurfacePatch
from planning.kinematics import ArmKinematics
from planning.safety import CheckedPose, HeadEnvelope, PoseRejected, WallPlane, check_pose


@dataclass(frozen=True)
class PlanSettings:
    """How a station is planned. At most ``max_poses`` automatic poses; ``min_overlap`` the
    least shared fraction of neighbouring fields; ``reach_step_mm`` the grid the part in reach
    is sampled on; ``raster_mm`` the raster coverage is measured on; the arm's top joint speeds
    (UR10e), the fraction of them moves use, settling after a move and one measurement's time
    for the duration."""

    max_poses: int = 25
    min_overlap: float = 0.25
    overlap_margin: float = 0.03
    """Planned above ``min_overlap`` by this, so that the overlap measured on the raster with
    the poses as checked (and later as the arm reaches them) stays above it."""
    reach_step_mm: float = 100.0
    raster_mm: float = 2.0
    joint_speed_rad_s: tuple[float, ...] = tuple(
        np.deg2rad((120.0, 120.0, 180.0, 180.0, 180.0, 180.0))
    )
    speed_fraction: float = 0.25
    settle_s: float = 0.3
    measurement_s: float = 15.0


@dataclass(frozen=True)
class StationContext:
    """What every pose of a station is checked against: the arm's kinematics, the walls and
    the head's envelope in the base frame, the clearance, the head on the flange."""

    kinematics: ArmKinematics
    walls: Sequence[WallPlane]
    envelope: HeadEnvelope
    clearance_mm: float
    T_flange_head: np.ndarray


def facing_pose(
    point: np.ndarray, normal: np.ndarray, along: np.ndarray, *, distance_mm: float
) -> np.ndarray:
    """``T_frame_head`` (4, 4) looking at ``point`` along ``-normal`` from ``distance_mm``,
    head x along ``along`` (projected into the view plane)."""
    z = -np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    x = np.asarray(along, dtype=float) - (np.asarray(along, dtype=float) @ z) * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    T[:3, 3] = np.asarray(point, dtype=float) - distance_mm * z
    return T


def check_spot(
    patch: SurfacePatch,
    u_mm: float,
    v_mm: float,
    context: StationContext,
    field_: HeadField,
    *,
    reference_joints_rad: np.ndarray | None = None,
    label: str = "pose",
) -> CheckedPose:
    """The checked flange pose facing patch spot (u, v) (PoseRejected if it fails)."""
    T_base_head = facing_pose(
        patch.point(u_mm, v_mm), patch.normal, patch.u_axis, distance_mm=field_.working_distance_mm
    )
    return check_pose(
        T_base_head @ np.linalg.inv(context.T_flange_head),
        kinematics=context.kinematics,
        walls=context.walls,
        envelope=context.envelope,
        clearance_mm=context.clearance_mm,
        reference_joints_rad=reference_joints_rad,
        label=label,
    )


def reach_grid(
    patch: SurfacePatch, context: StationContext, field_: HeadField, step_mm: float
) -> np.ndarray:
    """(rows, columns) bool: whether a pose facing each spot (multiples of ``step_mm``, edges
    included) at the working distance passes its check (reach, joint limits and clearance, as
    before any move): the part of the section in reach."""
    us = np.linspace(0.0, patch.size_mm[0], max(2, int(round(patch.size_mm[0] / step_mm)) + 1))
    vs = np.linspace(0.0, patch.size_mm[1], max(2, int(round(patch.size_mm[1] / step_mm)) + 1))
    reach = np.zeros((len(vs), len(us)), dtype=bool)
    for j, v in enumerate(vs):
        for i, u in enumerate(us):
            try:
                check_spot(patch, u, v, context, field_)
                reach[j, i] = True
            except PoseRejected:
                pass
    return reach


def reach_spots(patch: SurfacePatch, reach: np.ndarray) -> np.ndarray:
    """(m, 2) (u, v) mm of the reachable spots of a reach grid over ``patch``."""
    rows, columns = np.nonzero(reach)
    return np.stack(
        [
            columns / (reach.shape[1] - 1) * patch.size_mm[0],
            rows / (reach.shape[0] - 1) * patch.size_mm[1],
        ],
        axis=1,
    )


def _spans(
    shape: tuple[int, int], share: tuple[float, ...], field_: HeadField, settings: PlanSettings
) -> tuple[float, float]:
    """What a grid of ``shape`` (columns, rows) covers of ``share`` at the planned overlap
    (mm, mm)."""
    step = 1.0 - settings.min_overlap - settings.overlap_margin
    return (
        min(share[1] - share[0], field_.width_mm * (1 + (shape[0] - 1) * step)),
        min(share[3] - share[2], field_.height_mm * (1 + (shape[1] - 1) * step)),
    )


def grid_shape(
    share: tuple[float, ...], field_: HeadField, settings: PlanSettings
) -> tuple[int, int]:
    """(columns, rows) of at most ``max_poses`` that cover most of ``share`` (u0, u1, v0, v1),
    the fewest poses among equals."""
    shapes = [
        (c, r)
        for c in range(1, settings.max_poses + 1)
        for r in range(1, settings.max_poses // c + 1)
    ]
    return max(
        shapes, key=lambda s: (round(np.prod(_spans(s, share, field_, settings)), 3), -s[0] * s[1])
    )


def assigned_window(
    patch: SurfacePatch,
    reach: np.ndarray,
    field_: HeadField,
    settings: PlanSettings,
    share_mm: tuple[float, float, float, float] | None = None,
) -> tuple[tuple[float, ...], tuple[int, int]]:
    """(u0, u1, v0, v1) mm: the window a grid of at most ``max_poses`` fields covers with
    ``min_overlap`` between neighbours, centred on the reachable spots, inside ``share_mm``
    (this station's share of the patch; default all of it); and the grid's (columns, rows),
    chosen by :func:`grid_shape`."""
    share = share_mm if share_mm is not None else (0.0, patch.size_mm[0], 0.0, patch.size_mm[1])
    spots = reach_spots(patch, reach)
    spots = spots[
        (spots[:, 0] >= share[0])
        & (spots[:, 0] <= share[1])
        & (spots[:, 1] >= share[2])
        & (spots[:, 1] <= share[3])
    ]
    if not len(spots):
        raise PoseRejected(
            "out_of_reach",
            "no spot of the section is in reach from this station: move the platform or the lift",
        )
    shape = grid_shape(share, field_, settings)
    window = []
    for k, span in enumerate(_spans(shape, share, field_, settings)):
        low, high = share[2 * k], share[2 * k + 1]
        start = float(np.clip(spots[:, k].mean() - span / 2, low, high - span))
        window += [start, start + span]
    return tuple(window), shape


def row_counts(shape: tuple[int, int], max_poses: int) -> tuple[int, ...]:
    """Poses in each row of a grid of ``shape`` (columns, rows). A grid that leaves fewer
    poses of the budget unused than it has rows spends them: one more pose in as many rows
    (the middle ones first), for more overlap there; a smaller grid is kept as it is."""
    columns, rows = shape
    spare = max_poses - columns * rows
    if spare <= 0 or spare >= rows:
        return (columns,) * rows
    middle_first = sorted(range(rows), key=lambda j: (abs(j - (rows - 1) / 2), j))[:spare]
    return tuple(columns + (j in middle_first) for j in range(rows))


def grid_spots(window: Sequence[float], field_: HeadField, counts: Sequence[int]) -> np.ndarray:
    """(sum(counts), 2) spots (u, v) spread evenly over ``window``, ``counts[j]`` in row j
    (:func:`row_counts`), in serpentine order (even rows left to right, odd rows back)."""
    u0, u1, v0, v1 = window
    vs = np.linspace(
        v0 + min(field_.height_mm, v1 - v0) / 2,
        v1 - min(field_.height_mm, v1 - v0) / 2,
        len(counts),
    )
    spots = []
    for j, (v, count) in enumerate(zip(vs, counts, strict=True)):
        us = np.linspace(
            u0 + min(field_.width_mm, u1 - u0) / 2, u1 - min(field_.width_mm, u1 - u0) / 2, count
        )
        spots += [(u, v) for u in (us if j % 2 == 0 else us[::-1])]
    return np.array(spots)
