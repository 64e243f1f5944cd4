"""Making a section's :class:`cell.run.plan.RunPlan`: its stations' automatic poses from the
campaign planner, and manual poses from a clicked point and normal or a coverage hole."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from datetime import UTC, datetime
from typing import cast

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.pose.chain import T_flange_head_of
from cell.pose.positioning import Station
from cell.pose.stations import head_field, nominal_T_room_base, station_context
from cell.run.campaign import plan_section
from cell.run.plan import PlannedPose, RunError, RunPlan, new_run_id
from cell.site.model import Site
from planning.kinematics import ArmKinematics
from planning.manual_pose import manual_pose
from planning.safety import CheckedPose
from planning.view_plan import PlanSettings

logger = logging.getLogger("scancell.cell")


def station_of(site: Site, section_name: str, station: tuple[str, float]) -> Station:
    """The :class:`Station` of ``section_name`` at (platform position, lift height)."""
    wall, section = site.section(section_name)
    spots = {s.name: s for s in section.platform_positions}
    if station[0] not in spots or float(station[1]) not in section.lift_heights_mm:
        raise RunError(
            f"{site.path}: section {section_name} has no platform position {station[0]!r} "
            f"at lift {station[1]:.0f} mm "
            f"(positions: {', '.join(spots)}; "
            f"lift heights: {', '.join(f'{h:.0f}' for h in section.lift_heights_mm)})"
        )
    return Station(site, wall, section, spots[station[0]], float(station[1]))


def planned_pose(
    index: int,
    station: Station,
    kind: str,
    label: str,
    pose: CheckedPose,
    T_room_base: np.ndarray,
    T_flange_head: np.ndarray,
    spot_mm: Sequence[float],
) -> PlannedPose:
    """A checked pose (base frame of ``T_room_base``) as a plan's pose: the head's room target."""
    return PlannedPose(
        index,
        station.spot.name,
        station.lift_height_mm,
        kind,
        label,
        T_room_base @ pose.T_base_flange @ T_flange_head,
        tuple(float(q) for q in pose.joints_rad),
        (float(spot_mm[0]), float(spot_mm[1])),
    )


def plan_run(
    site: Site,
    section_name: str,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None,
    *,
    stations: Sequence[tuple[str, float]] | None = None,
    settings: PlanSettings = PlanSettings(),
    when: datetime | None = None,
) -> RunPlan:
    """The run of ``section_name``: every station's automatic poses in its share of the
    section (only ``stations``, (platform position, lift height), where given)."""
    wall, section = site.section(section_name)
    results, _ = plan_section(site, wall, section, kinematics, hand_eye, settings)
    wanted = None if stations is None else {(name, float(height)) for name, height in stations}
    poses: list[PlannedPose] = []
    windows: list[tuple[str, float, tuple[float, float, float, float]]] = []
    for result in results:
        key = (result.platform_position, result.lift_height_mm)
        if wanted is not None and key not in wanted:
            continue
        if result.plan is None:
            logger.warning("%s at lift %.0f mm: %s; it is left out of the run", *key, result.reason)
            continue
        station = station_of(site, section_name, key)
        T_room_base = nominal_T_room_base(station)
        for k, (pose, spot) in enumerate(zip(result.plan.poses, result.plan.spots_mm, strict=True)):
            poses.append(
                planned_pose(
                    len(poses),
                    station,
                    "auto",
                    f"{key[0]} lift {key[1]:.0f} auto {k + 1}",
                    pose,
                    T_room_base,
                    T_flange_head_of(hand_eye),
                    spot,
                )
            )
        # cast: assigned_mm holds four values, and tuple() does not keep that count
        windows.append(
            (
                *key,
                cast(
                    "tuple[float, float, float, float]",
                    tuple(float(x) for x in result.plan.assigned_mm),
                ),
            )
        )
    if not poses:
        raise RunError(
            f"{site.path}: nothing of section {section_name} can be planned "
            "from the stations asked for"
        )
    created = (when or datetime.now(UTC)).astimezone(UTC)
    return RunPlan(
        new_run_id(section_name, created),
        site.path,
        section_name,
        created.isoformat(timespec="seconds"),
        hand_eye.id if hand_eye else None,
        tuple(poses),
        tuple(windows),
    )


def clicked_pose(
    plan: RunPlan,
    site: Site,
    station: tuple[str, float],
    point_room: np.ndarray,
    normal_room: np.ndarray,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None,
    T_room_base: np.ndarray,
    *,
    tilt_deg: tuple[float, float] = (0.0, 0.0),
    label: str = "manual",
) -> PlannedPose:
    """A manual pose facing ``point_room`` (3,) whose surface faces ``normal_room`` (3,), as
    the viewer's click gives them, checked from ``T_room_base`` (PoseRejected with the reason)."""
    at = station_of(site, plan.section, station)
    T_base_room = np.linalg.inv(T_room_base)
    point = T_base_room[:3, :3] @ np.asarray(point_room, dtype=float) + T_base_room[:3, 3]
    normal = T_base_room[:3, :3] @ np.asarray(normal_room, dtype=float)
    context = station_context(at, T_room_base, kinematics, hand_eye)
    pose = manual_pose(
        point,
        normal,
        context,
        head_field(),
        tilt_deg=tilt_deg,
        along=T_base_room[:3, :3] @ at.wall.u_axis,
        label=label,
    )
    local = np.asarray(point_room, dtype=float) - at.wall.T_room_section(at.section)[:3, 3]
    spot = (float(local @ at.wall.u_axis), float(local @ at.wall.v_axis))
    return planned_pose(
        -1, at, "manual", label, pose, T_room_base, T_flange_head_of(hand_eye), spot
    )
