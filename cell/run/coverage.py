"""Coverage of a run's station from its actual measurements, and manual poses for its holes.
Measurements are placed with the pose they recorded: as the cell believed it, the frame the plan
was made in.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cell.archive.store import POINTS, read_record
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.pose.stations import head_field, nominal_T_room_base, section_patch, station_context
from cell.run.engine import recorded_poses
from cell.run.plan import PlannedPose, RunPlan
from cell.run.planner import planned_pose, station_of
from cell.site.model import Site
from headdriver.scan import Scan
from planning.coverage import Coverage, measured_coverage
from planning.hole_poses import propose_hole_poses
from planning.kinematics import ArmKinematics

logger = logging.getLogger("scancell.cell")
HOLE_PIECE = 0.6
"""Holes are cut into pieces of at most this fraction of the field, so that a view aimed at a
piece's centre sees all of it with room to spare for a tilt."""


def station_clouds(
    archive: Path,
    plan: RunPlan,
    station: tuple[str, float],
    kinds: Sequence[str] = ("auto", "manual"),
) -> list[tuple[np.ndarray, np.ndarray]]:
    """(points (n, 3) float64 room frame, T_room_head (4, 4)) of every valid measurement of
    ``station`` in the run, of ``kinds``: its points (head frame) put in the room frame with the
    pose it recorded (``T_room_head``, as the cell believed it: the frame the plan was made in)."""
    wanted = {p.index for p in plan.poses if p.station == tuple(station) and p.kind in kinds}
    clouds = []
    for index, folder in sorted(recorded_poses(archive, plan.run_id).items()):
        record = read_record(folder)
        if index not in wanted or record["status"] != "ok":
            continue
        T = np.asarray(record["pose"]["T_room_head"], dtype=float)
        points = Scan.load_ply(folder / POINTS).points.astype(np.float64)
        clouds.append((points @ T[:3, :3].T + T[:3, 3], T))
    return clouds


def station_coverage(
    archive: Path,
    site: Site,
    plan: RunPlan,
    station: tuple[str, float],
    kinds: Sequence[str] = ("auto", "manual"),
    split_mm: tuple[float, float] | None = None,
) -> tuple[Coverage, list[np.ndarray]]:
    """Coverage of the station's assigned window of the section by its measurements of
    ``kinds`` (rasterised, :func:`planning.coverage.measured_coverage`), and their head poses
    (room frame); ``split_mm`` cuts large holes."""
    at = station_of(site, plan.section, station)
    clouds = station_clouds(archive, plan, station, kinds)
    patch = section_patch(at, np.eye(4))
    coverage = measured_coverage(
        patch, [points for points, _ in clouds], window_mm=plan.window(station), split_mm=split_mm
    )
    return coverage, [T for _, T in clouds]


def hole_poses(
    archive: Path,
    site: Site,
    plan: RunPlan,
    station: tuple[str, float],
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None,
    *,
    limit: int,
    at_least: int = 0,
) -> tuple[list[PlannedPose], Coverage]:
    """Manual poses for the largest holes of the station's coverage (at most ``limit``; if
    fewer holes are large enough, the ``at_least`` largest holes of any size), and the
    coverage they were proposed from. The poses are proposed as an operator would click them
    (:mod:`planning.hole_poses`: tilted where a hole was in view), checked from the site file's
    station."""
    at = station_of(site, plan.section, station)
    T_room_base = nominal_T_room_base(at)
    field = head_field()
    coverage, T_room_heads = station_coverage(
        archive,
        site,
        plan,
        station,
        split_mm=(HOLE_PIECE * field.width_mm, HOLE_PIECE * field.height_mm),
    )
    patch = section_patch(at, T_room_base)
    T_base_room = np.linalg.inv(T_room_base)
    context = station_context(at, T_room_base, kinematics, hand_eye)
    proposals = propose_hole_poses(
        coverage,
        patch,
        [T_base_room @ T for T in T_room_heads],
        context,
        field,
        limit=limit,
        min_area_mm2=None if sum(h.area_mm2 >= 25.0 for h in coverage.holes) >= at_least else 0.0,
    )
    poses = []
    for k, proposal in enumerate(proposals):
        if proposal.pose is None:
            logger.warning(
                "no pose can fill the hole at (%.0f, %.0f) mm: %s",
                *proposal.hole.centre_mm,
                proposal.reason,
            )
            continue
        tilt = (
            ""
            if proposal.tilt_deg == (0.0, 0.0)
            else f", tilted {proposal.tilt_deg[0]:g}/{proposal.tilt_deg[1]:g} deg"
        )
        label = (
            f"{station[0]} lift {station[1]:.0f} manual {k + 1} "
            f"(hole of {proposal.hole.area_mm2:.0f} mm2{tilt})"
        )
        poses.append(
            planned_pose(
                -1,
                at,
                "manual",
                label,
                proposal.pose,
                T_room_base,
                context.T_flange_head,
                proposal.hole.centre_mm,
            )
        )
    return poses, coverage
