"""Assembling the virtual cell: devices over one shared world, and its truth."""

from __future__ import annotations

from cell.design import LIGHT_NAMES, NOMINAL_CELL, CellDesign
from cell.devices.bundle import CellDevices
from cell.sim.arm import VirtualArm
from cell.sim.carriers import VirtualLift, VirtualPlatform
from cell.sim.head import build_virtual_head
from cell.sim.head_devices import VirtualCamera, VirtualLights, VirtualProjector
from cell.sim.render.sensor import SensorModel
from cell.sim.render.sources import ambient_source, light_sources, projector_source
from cell.sim.render.view import Illumination
from cell.sim.room.virtual_room import build_room
from cell.sim.truth import SimTruth
from cell.sim.world import VirtualWorld
from cell.site.model import Site
from headdriver.head_design import NOMINAL_HEAD, HeadDesign
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics

DEFAULT_SEED = 2026


def build_virtual_cell(
    site: Site,
    *,
    scale: float = 1.0,
    seed: int = DEFAULT_SEED,
    head_design: HeadDesign = NOMINAL_HEAD,
    cell_design: CellDesign = NOMINAL_CELL,
) -> tuple[CellDevices, SimTruth]:
    """The virtual cell for ``site``: devices (not yet connected) and the truth behind them.

    ``scale`` renders the cameras at that fraction of their resolution (1 = 3376 x 2704).
    """
    kinematics = ArmKinematics(UR10E_DH, UR10E_LIMITS)
    arm = VirtualArm(kinematics=kinematics, seed=seed)
    lift = VirtualLift(cell_design, seed=seed)
    platform = VirtualPlatform(seed=seed)
    head = build_virtual_head(head_design, seed)
    illumination = Illumination(
        projector_source(),
        light_sources(),
        cell_design.head_lights(head.head_lights_mm, head_design.working_distance_mm)
        + cell_design.column_lights(),
        ambient_source(),
    )
    truth_holder: list[SimTruth] = []
    world = VirtualWorld(
        build_room(site),
        head,
        illumination,
        lambda: truth_holder[0].rig_pose(),
        scale=scale,
        seed=seed,
        sensor=SensorModel(),
        bayer_pattern=head_design.camera_bayer_pattern,
    )
    truth = SimTruth(world, arm, lift, platform)
    truth_holder.append(truth)
    devices = CellDevices(
        arm=arm,
        lift=lift,
        platform=platform,
        projector=VirtualProjector(world),
        cameras=(VirtualCamera(world, 0, "cam0"), VirtualCamera(world, 1, "cam1")),
        lights=VirtualLights(world, LIGHT_NAMES),
        kinematics=kinematics,
    )
    return devices, truth
