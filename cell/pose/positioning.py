"""Putting the cell in place: platform position, lift height, and the head facing a spot.

Every arm move goes through :func:`planning.safety.check_pose` with the site's walls and
clearance, computed from what the cell knows (entered platform position, reported lift
height, the hand-eye estimate).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from cell.design import NOMINAL_CELL, CellDesign
from cell.devices.bundle import CellDevices
from cell.devices.platform import PlatformPosition
from cell.pose import chain as pose_chain
from cell.site.model import PlatformSpot, Section, Site, Wall
from headdriver.head_design import NOMINAL_HEAD
from planning.safety import CheckedPose, HeadEnvelope, check_pose

logger = logging.getLogger("scancell.cell")


@dataclass(frozen=True)
class Station:
    """Where the cell stands: a section, a platform position and a lift height."""

    site: Site
    wall: Wall
    section: Section
    spot: PlatformSpot
    lift_height_mm: float

    @classmethod
    def first_of(cls, site: Site, section_name: str) -> Station:
        wall, section = site.section(section_name)
        return cls(site, wall, section, section.platform_positions[0], section.lift_heights_mm[0])


def set_up(devices: CellDevices, station: Station) -> PlatformPosition:
    """Confirm the platform position (as the operator would) and move the lift."""
    position = PlatformPosition(station.spot.name, station.wall.T_room_platform(station.spot))
    devices.platform.confirm_position(position)
    devices.lift.move_to(station.lift_height_mm)
    return position


def T_room_base_now(devices: CellDevices, design: CellDesign = NOMINAL_CELL) -> np.ndarray:
    """``T_room_base`` (4, 4) from the confirmed platform position and the reported lift height."""
    position = devices.platform.position()
    if position is None:
        raise RuntimeError(
            "no platform position confirmed yet: confirm where the platform stands first"
        )
    return pose_chain.T_room_base(position.T_room_platform, devices.lift.height_mm(), design)


def spot_on_section(station: Station, u_mm: float, v_mm: float) -> np.ndarray:
    """Room point (3,) at section coordinates (u, v) on the wall plane."""
    wall, section = station.wall, station.section
    return (
        wall.origin_mm
        + (section.u_mm[0] + u_mm) * wall.u_axis
        + (section.v_mm[0] + v_mm) * wall.v_axis
    )


def move_head(
    devices: CellDevices,
    station: Station,
    T_room_head: np.ndarray,
    *,
    label: str,
    T_flange_head: np.ndarray | None = None,
) -> CheckedPose:
    """Check and move to the pose that puts the head at ``T_room_head`` (4, 4)."""
    T_flange_head = NOMINAL_HEAD.T_flange_head() if T_flange_head is None else T_flange_head
    T_room_base = T_room_base_now(devices)
    pose = check_pose(
        pose_chain.flange_target(T_room_head, T_room_base, T_flange_head),
        kinematics=devices.kinematics,
        walls=pose_chain.walls_in_base(station.site, T_room_base),
        envelope=HeadEnvelope.box(),
        clearance_mm=station.site.safety.clearance_mm,
        reference_joints_rad=devices.arm.joint_positions(),
        label=label,
    )
    devices.arm.move_to(pose)
    logger.info("head at %s, clearance %.0f mm", label, pose.min_clearance_mm)
    return pose


def face_spot(
    devices: CellDevices,
    station: Station,
    u_mm: float,
    v_mm: float,
    *,
    T_flange_head: np.ndarray | None = None,
    distance_mm: float = NOMINAL_HEAD.working_distance_mm,
) -> CheckedPose:
    """Check and move to the pose that looks at section point (u, v) from ``distance_mm``."""
    target = pose_chain.head_facing(
        spot_on_section(station, u_mm, v_mm),
        station.wall.normal,
        station.wall.u_axis,
        distance_mm=distance_mm,
    )
    label = f"{station.section.name} at ({u_mm:.0f}, {v_mm:.0f}) mm"
    return move_head(devices, station, target, label=label, T_flange_head=T_flange_head)
