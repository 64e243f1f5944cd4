"""`cell capture`: move to a spot, take one full measurement, write the raw capture."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from cell.devices.bundle import CellDevices
from cell.devices.ur_pose import ur_pose_from_T
from cell.measure import MeasurementSettings, acquire
from cell.positioning import Station, T_room_base_now, face_spot, set_up
from cell.progress import ProgressLine
from cell.site import Site
from headdriver.capture_io import RawCapture, write_capture
from headdriver.head_design import NOMINAL_HEAD
from headdriver.patterns import SequenceSpec

logger = logging.getLogger("scancell.cell")


@dataclass(frozen=True)
class CaptureRequest:
    """Where to measure: a section, section coordinates (mm) of the spot, a folder to write."""

    section: str
    u_mm: float | None
    v_mm: float | None
    out: Path


def settings_for(site: Site) -> MeasurementSettings:
    head = site.head
    return MeasurementSettings(
        exposures_ms=head.exposures_ms,
        sequence=SequenceSpec(head.phase_steps, head.period_px, head.complementary),
        colour_exposures_ms=head.colour_exposures_ms,
    )


def _pose_record(devices: CellDevices, station: Station, T_flange_head: np.ndarray) -> dict:
    T_base_flange = devices.arm.reported_pose()
    position = devices.platform.position()
    T_room_base = T_room_base_now(devices)
    return {
        "T_base_flange_reported": T_base_flange.tolist(),
        "ur_pose_reported": ur_pose_from_T(T_base_flange),
        "joints_rad": devices.arm.joint_positions().tolist(),
        "lift_height_mm": devices.lift.height_mm(),
        "platform": {"name": position.name, "T_room_platform": position.T_room_platform.tolist()},
        "T_flange_head": T_flange_head.tolist(),
        "T_flange_head_source": "nominal head design (no hand-eye calibration yet)",
        "T_room_head": (T_room_base @ T_base_flange @ T_flange_head).tolist(),
        "site": station.site.path, "wall": station.wall.name, "section": station.section.name,
    }


def take_capture(devices: CellDevices, site: Site, request: CaptureRequest, *, source: str) -> tuple[RawCapture, Path]:
    """Set up, move, measure and write; the devices are left connected and safe."""
    station = Station.first_of(site, request.section)
    width, height = station.section.size_mm
    u = width / 2 if request.u_mm is None else request.u_mm
    v = height / 2 if request.v_mm is None else request.v_mm
    set_up(devices, station)
    T_flange_head = NOMINAL_HEAD.T_flange_head()
    face_spot(devices, station, u, v, T_flange_head=T_flange_head)
    created = datetime.now(timezone.utc)
    capture = acquire(devices, settings_for(site), progress=ProgressLine("measure"))
    capture.metadata.update({
        "id": created.strftime("%Y%m%d_%H%M%S"),
        "created": created.isoformat(timespec="seconds"),
        "source": source,
        "spot_section_mm": [u, v],
        "pose": _pose_record(devices, station, T_flange_head),
    })
    folder = write_capture(capture, request.out, progress=ProgressLine("write"))
    logger.info("wrote %s (%d frames)", folder, len(capture.frames))
    return capture, folder
