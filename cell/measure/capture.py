"""`cell capture`: move to a spot, take one full measurement, write the raw capture."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.devices.bundle import CellDevices
from cell.devices.ur_pose import ur_pose_from_T
from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.chain import T_flange_head_of, chain_record
from cell.pose.positioning import Station, face_spot, set_up
from cell.progress import ProgressLine
from cell.site.model import Site
from headdriver.capture_io import RawCapture, write_capture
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
        colour_lights=site.lights.colour,
    )


def pose_record(
    devices: CellDevices, station: Station, hand_eye: HandEyeCalibration | None
) -> dict:
    """Where the measurement was taken, as the cell knows it: the pose chain's links as read
    now (platform position, lift height, reported arm pose), ``T_room_head`` and the
    calibration ids (:func:`cell.pose.chain.chain_record`)."""
    T_base_flange = devices.arm.reported_pose()
    position = devices.platform.position()
    if position is None:
        raise RuntimeError(
            "no platform position confirmed: confirm where the platform stands before measuring"
        )
    chain = chain_record(
        position.T_room_platform, devices.lift.height_mm(), T_base_flange, hand_eye
    )
    platform = {"name": position.name, "T_room_platform": chain.pop("T_room_platform")}
    return {
        **chain,
        "ur_pose_reported": ur_pose_from_T(T_base_flange),
        "joints_rad": devices.arm.joint_positions().tolist(),
        "platform": platform,
        "site": station.site.path,
        "wall": station.wall.name,
        "section": station.section.name,
    }


def take_capture(
    devices: CellDevices,
    site: Site,
    request: CaptureRequest,
    *,
    source: str,
    hand_eye: HandEyeCalibration | None = None,
) -> tuple[RawCapture, Path]:
    """Set up, move, measure and write; the devices are left connected and safe. ``hand_eye``:
    the head's calibrated pose on the flange, for aiming and the pose record (None: the
    nominal design, and the record says so)."""
    station = Station.first_of(site, request.section)
    width, height = station.section.size_mm
    u = width / 2 if request.u_mm is None else request.u_mm
    v = height / 2 if request.v_mm is None else request.v_mm
    set_up(devices, station)
    face_spot(devices, station, u, v, T_flange_head=T_flange_head_of(hand_eye))
    created = datetime.now(UTC)
    capture = acquire(devices, settings_for(site), progress=ProgressLine("measure"))
    capture.metadata.update(
        {
            "id": created.strftime("%Y%m%d_%H%M%S"),
            "created": created.isoformat(timespec="seconds"),
            "source": source,
            "spot_section_mm": [u, v],
            "pose": pose_record(devices, station, hand_eye),
        }
    )
    folder = write_capture(capture, request.out, progress=ProgressLine("write"))
    logger.info("wrote %s (%d frames)", folder, len(capture.frames))
    return capture, folder
