"""`cell demo`: the main job on the virtual cell, stage by stage, ending in report.json.

Stages: calibrate the head, hand-eye and colour; capture and decode one measurement; check
colour; run the demo section's first station; align its day. Figures against the virtual truth
are marked ``virtual_cell_*``, except the alignment's ``rms_before_mm`` and ``rms_after_mm``.
"""

from __future__ import annotations

import json
import logging
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from cell.backends import Referee, Stagehand, VirtualCell, open_virtual_cell
from cell.calibrate.colour import calibrate_colour_job, pair_summary
from cell.calibrate.hand_eye.file import DEFAULT_NAME as DEFAULT_HAND_EYE_NAME
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.calibrate.hand_eye.job import calibrate_hand_eye_job
from cell.calibrate.head import calibrate_head_job
from cell.checks.colour import run_colour_check
from cell.checks.neighbours import run_pose_chain_check
from cell.devices.bundle import CellDevices
from cell.measure.capture import CaptureRequest, settings_for, take_capture
from cell.measure.capture_check import check_capture
from cell.measure.lights import lights_in_head
from cell.measure.point_colour import scan_colour
from cell.nightly.job import align_day
from cell.nightly.schedule import AlignmentCluster
from cell.pose.positioning import Station
from cell.progress import StageProgress
from cell.run.engine import RunHooks
from cell.run.measurement import Processing
from cell.run.plan import PlannedPose
from cell.run.session import RunSession
from cell.site.model import Site
from cell.site.parse import load_site
from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import read_capture
from headdriver.decoding.decode import decode_capture
from scancolour.calibration_file import ColourCalibration

logger = logging.getLogger("scancell.cell")
DEMO_SECTION = "north-panel-A"
DEMO_STATION = ("P1", 700.0)
DEMO_MANUAL_POSES = 4
CALIBRATION_VIEWS = 12


def run_demo(site_path: Path, out: Path, *, scale: float, seed: int | None) -> dict:
    """Run every stage; write ``out/report.json``; return the report."""
    started = time.monotonic()
    out.mkdir(parents=True, exist_ok=True)
    site = load_site(site_path)
    cell = open_virtual_cell(site, scale=scale, seed=seed)
    run_id = datetime.now(UTC).strftime("%Y%m%d_%H%M%S")
    report: dict = {
        "scancell": "demo",
        "site": str(site_path),
        "scale": scale,
        "seed": seed,
        "stages": {},
    }
    with cell.devices as devices:
        calibration = _calibrate(devices, site, cell.stagehand, out, report)
        hand_eye = _calibrate_hand_eye(devices, site, cell, calibration, out, report)
        colour_calibration = _calibrate_colour(
            devices, site, cell.stagehand, calibration, hand_eye, out, report
        )
        # one measurement of the demo section, its pose record built with the hand-eye
        # calibration, checked from its images
        capture, folder = take_capture(
            devices,
            site,
            CaptureRequest(DEMO_SECTION, None, None, out / "captures" / run_id),
            source="virtual",
            hand_eye=hand_eye,
        )
        report["stages"]["capture"] = {
            "capture": str(folder),
            "acquisition_s": capture.metadata["timings"]["acquisition_s"],
            "check": check_capture(folder),
            "hand_eye_calibration_id": capture.metadata["pose"]["hand_eye_calibration_id"],
            "virtual_cell_pose_errors": cell.referee.pose_chain_report(capture.metadata["pose"]),
        }
        _decode(
            folder,
            calibration,
            colour_calibration,
            cell.referee,
            out / "scans" / f"{run_id}.ply",
            report,
        )
        _colour_check(devices, site, cell, calibration, colour_calibration, hand_eye, report)
        processing = Processing(calibration, colour_calibration, hand_eye, settings_for(site))
        _run_section(devices, site, cell.referee, processing, out, report)
    _align_section(out / "archive", cell.referee, report)
    report["duration_s"] = round(time.monotonic() - started, 1)
    report["report"] = str(out / "report.json")
    (out / "report.json").write_text(json.dumps(report, indent=2))
    return report


def _calibrate(
    devices: CellDevices, site: Site, stagehand: Stagehand, out: Path, report: dict
) -> HeadCalibration:
    """The head calibrated from :data:`CALIBRATION_VIEWS` views of the ChArUco board."""
    started = time.monotonic()
    calibration = calibrate_head_job(
        devices,
        site,
        section=DEMO_SECTION,
        views=CALIBRATION_VIEWS,
        place_board=stagehand.place_charuco,
    )
    stagehand.remove_artefact("charuco")
    path = calibration.save(out / "head-calibration.json")
    report["stages"]["calibrate_head"] = {
        "calibration": str(path),
        "id": calibration.id,
        **calibration.report,
        "duration_s": round(time.monotonic() - started, 1),
    }
    return calibration


def _calibrate_hand_eye(
    devices: CellDevices,
    site: Site,
    cell: VirtualCell,
    head: HeadCalibration,
    out: Path,
    report: dict,
) -> HandEyeCalibration:
    """The head's pose on the flange (hand-eye) from arm poses round the same board, and how
    far neighbouring measurements are apart before ICP (against the virtual truth)."""
    started = time.monotonic()
    hand_eye = calibrate_hand_eye_job(
        devices, site, head, section=DEMO_SECTION, place_board=cell.stagehand.place_charuco
    )
    cell.stagehand.remove_artefact("charuco")
    path = hand_eye.save(out / DEFAULT_HAND_EYE_NAME)
    translation_mm, rotation_deg = cell.referee.hand_eye_error(hand_eye.T_flange_head)
    chain = run_pose_chain_check(
        devices, cell.referee, Station.first_of(site, DEMO_SECTION), hand_eye
    )
    report["stages"]["calibrate_hand_eye"] = {
        "calibration": str(path),
        "id": hand_eye.id,
        **hand_eye.report,
        "virtual_cell_translation_error_mm": round(translation_mm, 4),
        "virtual_cell_rotation_error_deg": round(rotation_deg, 5),
        "virtual_cell_neighbours": chain,
        "duration_s": round(time.monotonic() - started, 1),
    }
    return hand_eye


def _calibrate_colour(
    devices: CellDevices,
    site: Site,
    stagehand: Stagehand,
    head: HeadCalibration,
    hand_eye: HandEyeCalibration,
    out: Path,
    report: dict,
) -> ColourCalibration:
    """Colour calibrated from the ColorChecker."""
    started = time.monotonic()
    calibration = calibrate_colour_job(
        devices,
        site,
        head,
        section=DEMO_SECTION,
        place_chart=stagehand.place_colour_chart,
        hand_eye=hand_eye,
    )
    stagehand.remove_artefact(calibration.chart)
    path = out / "colour-calibration.json"
    calibration.save(path)
    report["stages"]["calibrate_colour"] = {
        "calibration": str(path),
        "id": calibration.id,
        "pairs": pair_summary(calibration),
        "duration_s": round(time.monotonic() - started, 1),
    }
    return calibration


def _colour_check(
    devices: CellDevices,
    site: Site,
    cell: VirtualCell,
    head: HeadCalibration,
    calibration: ColourCalibration,
    hand_eye: HandEyeCalibration,
    report: dict,
) -> None:
    """The colour check's figures (:func:`cell.checks.colour.run_colour_check`)."""
    started = time.monotonic()
    figures = run_colour_check(
        devices,
        cell.stagehand,
        cell.referee,
        site,
        head,
        calibration,
        section=DEMO_SECTION,
        hand_eye=hand_eye,
    )
    report["stages"]["colour_check"] = {
        **figures,
        "duration_s": round(time.monotonic() - started, 1),
    }


def _decode(
    folder: Path,
    calibration: HeadCalibration,
    colour_calibration: ColourCalibration,
    referee: Referee,
    scan_path: Path,
    report: dict,
) -> None:
    """Decode the capture in ``folder`` with the head calibration, colour every point, and
    score its relief against the virtual truth."""
    started = time.monotonic()
    capture = read_capture(folder)
    scan, maps = decode_capture(capture, calibration)
    pose = capture.metadata["pose"]
    lights = lights_in_head(
        np.asarray(pose["T_base_flange_reported"]), np.asarray(pose["T_flange_head"])
    )
    scan = scan.with_colour(scan_colour(capture, scan, colour_calibration, calibration, lights).lab)
    assert scan.lab is not None  # with_colour just set it
    scan_path.parent.mkdir(parents=True, exist_ok=True)
    scan.save_ply(scan_path)
    report["stages"]["decode"] = {
        "scan": str(scan_path),
        "points": len(scan),
        "duration_s": round(time.monotonic() - started, 2),
        "valid_fraction_hdr": [round(float(m.valid.mean()), 4) for m in maps],
        "valid_fraction_best_single": [
            round(float(m.usable_per_exposure.max() / m.valid.size), 4) for m in maps
        ],
        "predicted_sigma_median_mm": round(float(np.nanmedian(scan.sigma_mm)), 4),
        "coloured_fraction": round(float(np.isfinite(scan.lab).all(axis=1).mean()), 4),
        "virtual_cell_relief": referee.relief_report(scan, DEMO_SECTION),
    }


def _run_section(
    devices: CellDevices,
    site: Site,
    referee: Referee,
    processing: Processing,
    out: Path,
    report: dict,
) -> None:
    """The demo section's run at its first station: 25 automatic poses, then manual ones for
    the largest holes coverage left (at least two); the head's true clearance and true
    ``T_room_head`` at each pose (by measurement id: what alignment is scored against)."""
    started = time.monotonic()
    session = RunSession.start(
        site,
        DEMO_SECTION,
        out / "archive",
        processing.hand_eye,
        new=True,
        stations=[DEMO_STATION],
        fill_holes=DEMO_MANUAL_POSES,
    )
    clearances: list[float] = []
    true_poses: dict[str, list] = {}

    def score(pose: PlannedPose, folder: Path, record: dict) -> None:
        clearances.append(referee.head_clearance_mm(site))
        true_poses[folder.name] = np.round(referee.true_T_room_head(), 6).tolist()

    hooks = RunHooks(confirm_platform=lambda name, where: True, after_pose=score)
    run = session.execute_on(devices, processing, hooks, at_least=2)
    station = run["stations"][0]
    report.update(
        {
            "coverage": station["coverage"],
            "coverage_auto": station["coverage_auto"],
            "ik_failures": run["ik_failures"],
            "clearance_violations": run["clearance_violations"],
            "measurements": run["measurements"],
        }
    )
    report["stages"]["run_section"] = {
        **run,
        "automatic_poses": station["automatic"],
        "manual_poses": station["manual"],
        "clearance_required_mm": site.safety.clearance_mm,
        "virtual_cell_min_clearance_mm": round(min(clearances), 1),
        "virtual_cell_clearance_violations": sum(c < site.safety.clearance_mm for c in clearances),
        "virtual_cell_T_room_head": true_poses,
        "duration_s": round(time.monotonic() - started, 1),
    }


def _align_section(archive: Path, referee: Referee, report: dict) -> None:
    """The nightly job on the run's day (`cell align`, a local Dask cluster), scored against
    the virtual truth: how far apart overlapping measurements put the same surface before
    and after alignment (``rms_before_mm``, ``rms_after_mm``: against the virtual truth too,
    though not named ``virtual_cell_*``)."""
    started = time.monotonic()
    day = next(iter(report["stages"]["run_section"]["virtual_cell_T_room_head"]))[:8]
    with AlignmentCluster() as cluster:
        aligned = align_day(archive, day, cluster=cluster, progress=StageProgress("align"))
    figures = referee.alignment_scores(
        aligned, report["stages"]["run_section"]["virtual_cell_T_room_head"], DEMO_SECTION
    )
    report.update(
        {
            "rms_before_mm": figures["rms_before_mm"],
            "rms_after_mm": figures["rms_after_mm"],
            "model": aligned["model"],
        }
    )
    report["stages"]["align"] = {
        "output": aligned["output"],
        "workers": aligned["workers"],
        "stations": [
            {k: v for k, v in station.items() if k != "measurements"}
            for station in aligned["stations"]
        ],
        **figures,
        "duration_s": round(time.monotonic() - started, 1),
    }
