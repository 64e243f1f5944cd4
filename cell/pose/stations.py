"""The planner's view of a station: the section as a patch, the walls and the head in the
robot base frame (from the site file's platform position and lift height, before the cell
stands there), and the head's measured field."""

from __future__ import annotations

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.design import NOMINAL_CELL, CellDesign
from cell.pose import chain as pose_chain
from cell.pose.positioning import Station, spot_on_section
from headdriver.head_design import NOMINAL_HEAD, HeadDesign
from planning.footprint import HeadField, SurfacePatch
from planning.kinematics import ArmKinematics
from planning.safety import HeadEnvelope
from planning.station_plan import StationPlan, plan_station
from planning.view_plan import PlanSettings, StationContext


def head_field(head: HeadDesign = NOMINAL_HEAD) -> HeadField:
    """The projector's field at the working distance (where points are measured)."""
    projector, distance = head.projector_model(), head.working_distance_mm
    return HeadField(
        projector.width * distance / projector.fx,
        projector.height * distance / projector.fy,
        distance,
    )


def nominal_T_room_base(station: Station, design: CellDesign = NOMINAL_CELL) -> np.ndarray:
    """(4, 4) the base in the room where the site file puts the platform and the lift."""
    return pose_chain.T_room_base(
        station.wall.T_room_platform(station.spot), station.lift_height_mm, design
    )


def section_patch(station: Station, T_room_base: np.ndarray) -> SurfacePatch:
    """The station's section in the base frame."""
    T_base_room = np.linalg.inv(T_room_base)
    R, t = T_base_room[:3, :3], T_base_room[:3, 3]
    wall = station.wall
    return SurfacePatch(
        R @ spot_on_section(station, 0.0, 0.0) + t,
        R @ wall.u_axis,
        R @ wall.v_axis,
        R @ wall.normal,
        station.section.size_mm,
    )


def station_context(
    station: Station,
    T_room_base: np.ndarray,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None,
) -> StationContext:
    """What the station's poses are checked against (the site's walls and clearance)."""
    return StationContext(
        kinematics,
        pose_chain.walls_in_base(station.site, T_room_base),
        HeadEnvelope.box(),
        station.site.safety.clearance_mm,
        pose_chain.T_flange_head_of(hand_eye),
    )


def plan_for(
    station: Station,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None = None,
    *,
    T_room_base: np.ndarray | None = None,
    start_joints_rad: np.ndarray | None = None,
    settings: PlanSettings = PlanSettings(),
    share_mm: tuple[float, float, float, float] | None = None,
) -> StationPlan:
    """The automatic poses of ``station`` (at the site file's base pose unless ``T_room_base``;
    within ``share_mm`` (u0, u1, v0, v1) of its section, default all of it)."""
    T_room_base = nominal_T_room_base(station) if T_room_base is None else T_room_base
    return plan_station(
        section_patch(station, T_room_base),
        head_field(),
        station_context(station, T_room_base, kinematics, hand_eye),
        start_joints_rad=start_joints_rad,
        settings=settings,
        share_mm=share_mm,
    )
