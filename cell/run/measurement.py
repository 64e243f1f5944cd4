"""One pose of a run: check again, move, settle, capture, decode, colour, write. The pose is
checked against where the cell stands now, not where the plan assumed it, so that no pose
reaches the arm unchecked (decision 0005).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from cell.archive.store import node_path, write_measurement
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.devices.arm import UnreachablePoseError
from cell.devices.bundle import CellDevices
from cell.measure.acquire import MeasurementSettings, acquire
from cell.measure.capture import pose_record
from cell.measure.lights import lights_in_head
from cell.measure.point_colour import ColourCaptureError, scan_colour
from cell.pose import chain as pose_chain
from cell.pose.positioning import Station, T_room_base_now
from cell.run.plan import PlannedPose, RunPlan
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture
from headdriver.scan import Scan
from planning.safety import CheckedPose, HeadEnvelope, PoseRejected, check_pose
from scancolour.calibration_file import ColourCalibration

logger = logging.getLogger("scancell.cell")


@dataclass(frozen=True)
class Processing:
    """What every measurement of a run is taken and processed with; ``settle_s`` the wait
    after a move before the first image, ``source`` "virtual" or "hardware"."""

    head: HeadCalibration
    colour: ColourCalibration
    hand_eye: HandEyeCalibration | None
    settings: MeasurementSettings
    settle_s: float = 0.3
    source: str = "virtual"


class PoseFailed(Exception):
    """A pose that could not be measured; its failed record is in the archive at ``folder``."""

    def __init__(self, reason: str, folder: Path, record: dict) -> None:
        super().__init__(reason)
        self.reason, self.folder, self.record = reason, folder, record


def check_now(
    devices: CellDevices, station: Station, pose: PlannedPose, hand_eye: HandEyeCalibration | None
) -> CheckedPose:
    """The flange pose putting the head at ``pose.T_room_head`` from where the cell stands
    now (the confirmed platform position, the lift height the lift reports, the hand-eye
    calibration), checked (reach, joint limits, clearance); PoseRejected with the reason."""
    T_room_base = T_room_base_now(devices)
    target = pose_chain.flange_target(
        pose.T_room_head, T_room_base, pose_chain.T_flange_head_of(hand_eye)
    )
    return check_pose(
        target,
        kinematics=devices.kinematics,
        walls=pose_chain.walls_in_base(station.site, T_room_base),
        envelope=HeadEnvelope.box(),
        clearance_mm=station.site.safety.clearance_mm,
        reference_joints_rad=devices.arm.joint_positions(),
        label=pose.label,
    )


def _record(plan: RunPlan, pose: PlannedPose, processing: Processing, timings: dict) -> dict:
    return {
        "run": {
            "id": plan.run_id,
            "plan_index": pose.index,
            "plan_revision": plan.revision,
            "label": pose.label,
            "site": plan.site,
            "section": plan.section,
            "spot_section_mm": list(pose.spot_mm),
        },
        "planned": {"T_room_head": pose.T_room_head.tolist(), "joints_rad": list(pose.joints_rad)},
        "calibrations": {
            "head": processing.head.id,
            "colour": processing.colour.id,
            "hand_eye": processing.hand_eye.id if processing.hand_eye else None,
        },
        "exposures_ms": list(processing.settings.exposures_ms),
        "colour_exposures_ms": list(processing.settings.colour_exposures_ms),
        "source": processing.source,
        "timings": timings,
    }


def _measure(
    devices: CellDevices,
    station: Station,
    pose: PlannedPose,
    processing: Processing,
    timings: dict,
    record: dict,
    archive: Path,
) -> tuple[Scan, datetime]:
    """The coloured scan of ``pose`` and when its capture began (filling ``timings`` and
    ``record``)."""
    started = time.monotonic()
    checked = check_now(devices, station, pose, processing.hand_eye)
    devices.arm.move_to(checked)
    time.sleep(processing.settle_s)
    timings["move_s"] = round(time.monotonic() - started, 3)
    record["checked"] = {
        "joints_rad": checked.joints_rad.tolist(),
        "min_clearance_mm": checked.min_clearance_mm,
        "nearest_wall": checked.nearest_wall,
    }
    record["pose"] = pose_record(devices, station, processing.hand_eye)
    when = _free_time(archive, station, pose.kind)
    capture = acquire(devices, processing.settings)
    timings["acquisition_s"] = capture.metadata["timings"]["acquisition_s"]
    started = time.monotonic()
    scan, _ = decode_capture(capture, processing.head)
    timings["decode_s"] = round(time.monotonic() - started, 3)
    if not len(scan):
        raise ValueError(
            "no point decoded: the surface was out of the head's depth range, in shadow or blinding"
        )
    started = time.monotonic()
    T_base_flange, T_flange_head = (
        np.asarray(record["pose"]["T_base_flange_reported"]),
        pose_chain.T_flange_head_of(processing.hand_eye),
    )
    scan = scan.with_colour(
        scan_colour(
            capture,
            scan,
            processing.colour,
            processing.head,
            lights_in_head(T_base_flange, T_flange_head),
        ).lab
    )
    timings["colour_s"] = round(time.monotonic() - started, 3)
    return scan, when


def _free_time(archive: Path, station: Station, kind: str) -> datetime:
    """Now, to the second, waiting for the next second if a measurement of this node already
    has it."""
    while True:
        when = datetime.now(UTC)
        folder = node_path(
            archive, when, station.spot.name, station.lift_height_mm, kind
        ) / when.strftime("%Y%m%d_%H%M%S")
        if not folder.exists():
            return when
        time.sleep(1.0 - when.microsecond / 1e6 + 0.01)


def failure_cause(exc: Exception) -> str:
    """ "out_of_reach", "joint_limits" or "clearance" (refused by the check before moving),
    "controller_refused" (the arm's controller found no solution), or "no_points" (measured,
    nothing decoded or coloured)."""
    if isinstance(exc, PoseRejected):
        return exc.reason
    return "controller_refused" if isinstance(exc, UnreachablePoseError) else "no_points"


def take_pose(
    devices: CellDevices,
    station: Station,
    plan: RunPlan,
    pose: PlannedPose,
    archive: Path,
    processing: Processing,
) -> tuple[Path, dict]:
    """Measure ``pose`` and write it to ``archive`` whole (points and record): (folder, record);
    PoseFailed (after writing the failed record, saying why) where it is refused or yields
    nothing. A protective stop or a silent device propagates (the run pauses) and writes
    nothing."""
    timings: dict = {}
    record = _record(plan, pose, processing, timings)
    try:
        scan, when = _measure(devices, station, pose, processing, timings, record, archive)
    except (PoseRejected, UnreachablePoseError, ColourCaptureError, ValueError) as exc:
        record["failure"] = f"{type(exc).__name__}: {exc}"
        record["failure_cause"] = failure_cause(exc)
        folder = write_measurement(
            archive,
            _free_time(archive, station, pose.kind),
            station.spot.name,
            station.lift_height_mm,
            pose.kind,
            record,
            None,
        )
        raise PoseFailed(record["failure"], folder, record) from exc
    folder = write_measurement(
        archive, when, station.spot.name, station.lift_height_mm, pose.kind, record, scan
    )
    logger.info("%s: %d points written to %s", pose.label, len(scan), folder)
    return folder, record
