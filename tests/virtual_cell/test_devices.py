"""Devices: nothing happens before connect, failures name the device, and the cell always
ends in its safe state."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cell.devices.lift import LiftLimitError
from cell.devices.platform import PlatformPosition
from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.positioning import Station, face_spot, set_up
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.parse import load_site
from headdriver.device import DeviceNotConnectedError, DeviceTimeoutError
from planning.safety import PoseRejected

SITE = load_site(Path(__file__).resolve().parents[2] / "sites" / "demo-cabinet.toml")


def _cell(seed: int = 1):
    return build_virtual_cell(SITE, scale=0.1, seed=seed)


def test_no_command_before_connect() -> None:
    devices, _ = _cell()
    with pytest.raises(DeviceNotConnectedError, match="cam0: not connected"):
        devices.cameras[0].capture(50.0)
    with pytest.raises(DeviceNotConnectedError):
        devices.lift.move_to(700.0)
    devices.connect(timeout_s=1.0)
    assert devices.cameras[0].capture(50.0).dtype == np.uint16


def test_a_silent_device_stops_the_measurement_and_leaves_everything_off() -> None:
    devices, _ = _cell()
    devices.connect()
    set_up(devices, Station.first_of(SITE, "north-panel-A"))
    face_spot(devices, Station.first_of(SITE, "north-panel-A"), 600.0, 500.0)
    devices.cameras[1].faults.inject("no_answer", on_call=10)
    with pytest.raises(DeviceTimeoutError, match="cam1: did not answer"):
        acquire(devices, MeasurementSettings(exposures_ms=(50.0,)))
    assert devices.lights.lit() is None
    assert devices.projector._world.projector_frame is None  # the projector is dark


def test_lift_refuses_heights_outside_its_travel() -> None:
    devices, _ = _cell()
    devices.connect()
    with pytest.raises(LiftLimitError, match="outside the travel"):
        devices.lift.move_to(9000.0)


def test_entered_platform_position_is_off_by_centimetres() -> None:
    wall, section = SITE.section("north-panel-A")
    errors = []
    for seed in range(20):
        devices, truth = _cell(seed)
        devices.connect()
        entered = wall.T_room_platform(section.platform_positions[0])
        devices.platform.confirm_position(PlatformPosition("P1", entered))
        errors.append(np.linalg.norm(truth.T_room_platform()[:2, 3] - entered[:2, 3]))
    assert 5.0 < np.median(errors) < 40.0 and max(errors) < 80.0


def test_reported_lift_height_is_close_but_not_exact() -> None:
    devices, truth = _cell()
    devices.connect()
    devices.lift.move_to(1500.0)
    error = abs(truth.T_platform_base()[2, 3] - devices.lift.height_mm())
    assert 0.0 < error < 2.0


def test_pose_too_close_to_the_wall_is_refused_before_the_arm_moves() -> None:
    devices, _ = _cell()
    devices.connect()
    station = Station.first_of(SITE, "north-panel-A")
    set_up(devices, station)
    joints = devices.arm.joint_positions()
    with pytest.raises(PoseRejected, match="comes within .* of wall .north") as refusal:
        face_spot(devices, station, 600.0, 500.0, distance_mm=150.0)
    assert refusal.value.reason == "clearance"
    np.testing.assert_array_equal(devices.arm.joint_positions(), joints)
