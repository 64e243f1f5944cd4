"""`cell demo`: the main job on the virtual cell, stage by stage, ending in report.json.

Stages so far: calibrate the head from board views; calibrate the head's pose on the flange
(hand-eye) from 20 arm poses round the same board, and measure how far neighbouring
measurements are apart before ICP; calibrate colour from the ColorChecker; capture one
measurement of the demo section (its pose record built with the hand-eye calibration) and
check it from its images; decode it with that calibration and colour every point; the colour
check's figures; then a run of the demo section at its first station (25 automatic poses
and manual ones for the holes their coverage left) into ``out/archive``; last, the nightly
alignment of that day (`cell align`). Figures against the virtual truth are marked
``virtual_cell_*`` (the alignment's ``rms_before_mm`` and ``rms_after_mm`` too).
"""

from __future__ import annotations

import json
import logging
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from cell.nightly.job import align_day
from cell.nightly.schedule import AlignmentCluster
from cell.cli.align import AlignProgress
from cell.backends import open_cell
from cell.measure.capture_check import check_capture
from cell.calibrate.head import calibrate_head_job
from cell.measure.capture import CaptureRequest, settings_for, take_capture
from cell.cli.colour import pair_summary
from cell.calibrate.colour import calibrate_colour_job
from cell.checks.colour import run_colour_check
from cell.measure.lights import lights_in_head
from cell.calibrate.hand_eye.file import DEFAULT_NAME as DEFAULT_HAND_EYE_NAME
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.calibrate.hand_eye.job import calibrate_hand_eye_job
from cell.checks.neighbours import run_pose_chain_check
from cell.pose.positioning import Station
from cell.run.engine import RunHooks
from cell.run.measurement import Processing
from cell.run.session import RunSession
from cell.measure.point_colour import scan_colour
from cell.site.parse import load_site
from headdriver.calibration import HeadCalibration
from headdriver.capture_io import read_capture
from headdriver.decode import decode_capture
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
    devices, truth = open_cell(site, sim=True, scale=scale, seed=seed)
    run_id = datetime.now(timezone.utc).strftime("%Y%m%d_%H%M%S")
    report: dict = {"scancell": "demo", "site": str(site_path), "scale": scale, "seed": seed, "stages": {}}
    devices.connect()
    try:
        calibration = _calibrate(devices, site, truth, out, report)
        hand_eye = _calibrate_hand_eye(devices, site, truth, calibration, out, report)
        colour_calibration = _calibrate_colour(devices, site, truth, calibration, hand_eye, out, report)
        capture, folder = take_capture(devices, site, CaptureRequest(DEMO_SECTION, None, None, out / "captures" / run_id), source="virtual",
                                       hand_eye=hand_eye)
        report["stages"]["capture"] = {
            "capture": str(folder), "acquisition_s": capture.metadata["timings"]["acquisition_s"],
            "check": check_capture(folder),
            "hand_eye_calibration_id": capture.metadata["pose"]["hand_eye_calibration_id"],
            "virtual_cell_pose_errors": truth.pose_chain_report(capture.metadata["pose"]),
        }
        _decode(folder, calibration, colour_calibration, truth, out / "scans" / f"{run_id}.ply", report)
        _colour_check(devices, site, truth, calibration, colour_calibration, hand_eye, report)
        _run_section(devices, site, truth, Processing(calibration, colour_calibration, hand_eye, settings_for(site)), out, report)
    finally:
        devices.close()
    _align_section(out / "archive", truth, report)
    report["duration_s"] = round(time.monotonic() - started, 1)
    report["report"] = str(out / "report.json")
    (out / "report.json").write_text(json.dumps(report, indent=2))
    return report


def _calibrate(devices, site, truth, out: Path, report: dict) -> HeadCalibration:  # type: ignore[no-untyped-def]
    started = time.monotonic()
    calibration = calibrate_head_job(devices, site, section=DEMO_SECTION, views=CALIBRATION_VIEWS, place_board=truth.place_charuco)
    truth.remove_artefact("charuco")
    path = calibration.save(out / "head-calibration.json")
    report["stages"]["calibrate_head"] = {"calibration": str(path), "id": calibration.id, **calibration.report,
                                          "duration_s": round(time.monotonic() - started, 1)}
    return calibration


def _calibrate_hand_eye(devices, site, truth, head: HeadCalibration, out: Path, report: dict) -> HandEyeCalibration:  # type: ignore[no-untyped-def]
    started = time.monotonic()
    hand_eye = calibrate_hand_eye_job(devices, site, head, section=DEMO_SECTION, place_board=truth.place_charuco)
    truth.remove_artefact("charuco")
    path = hand_eye.save(out / DEFAULT_HAND_EYE_NAME)
    translation_mm, rotation_deg = truth.hand_eye_error(hand_eye.T_flange_head)
    chain = run_pose_chain_check(devices, truth, Station.first_of(site, DEMO_SECTION), hand_eye)
    report["stages"]["calibrate_hand_eye"] = {
        "calibration": str(path), "id": hand_eye.id, **hand_eye.report, "virtual_cell_translation_error_mm": round(translation_mm, 4),
        "virtual_cell_rotation_error_deg": round(rotation_deg, 5), "virtual_cell_neighbours": chain,
        "duration_s": round(time.monotonic() - started, 1)}
    return hand_eye


def _calibrate_colour(devices, site, truth, head: HeadCalibration, hand_eye: HandEyeCalibration, out: Path,  # type: ignore[no-untyped-def]
                      report: dict) -> ColourCalibration:
    started = time.monotonic()
    calibration = calibrate_colour_job(devices, site, head, section=DEMO_SECTION, place_chart=truth.place_colour_chart, hand_eye=hand_eye)
    truth.remove_artefact(calibration.chart)
    path = out / "colour-calibration.json"
    calibration.save(path)
    report["stages"]["calibrate_colour"] = {"calibration": str(path), "id": calibration.id, "pairs": pair_summary(calibration),
                                            "duration_s": round(time.monotonic() - started, 1)}
    return calibration


def _colour_check(devices, site, truth, head: HeadCalibration, calibration: ColourCalibration,  # type: ignore[no-untyped-def]
                  hand_eye: HandEyeCalibration, report: dict) -> None:
    started = time.monotonic()
    figures = run_colour_check(devices, truth, site, head, calibration, section=DEMO_SECTION, hand_eye=hand_eye)
    report["stages"]["colour_check"] = {**figures, "duration_s": round(time.monotonic() - started, 1)}


def _decode(folder: Path, calibration: HeadCalibration, colour_calibration: ColourCalibration, truth, scan_path: Path,  # type: ignore[no-untyped-def]
            report: dict) -> None:
    started = time.monotonic()
    capture = read_capture(folder)
    scan, maps = decode_capture(capture, calibration)
    pose = capture.metadata["pose"]
    lights = lights_in_head(np.asarray(pose["T_base_flange_reported"]), np.asarray(pose["T_flange_head"]))
    scan = scan.with_colour(scan_colour(capture, scan, colour_calibration, calibration, lights).lab)
    scan_path.parent.mkdir(parents=True, exist_ok=True)
    scan.save_ply(scan_path)
    report["stages"]["decode"] = {
        "scan": str(scan_path), "points": len(scan), "duration_s": round(time.monotonic() - started, 2),
        "valid_fraction_hdr": [round(float(m.valid.mean()), 4) for m in maps],
        "valid_fraction_best_single": [round(float(m.usable_per_exposure.max() / m.valid.size), 4) for m in maps],
        "predicted_sigma_median_mm": round(float(np.nanmedian(scan.sigma_mm)), 4),
        "coloured_fraction": round(float(np.isfinite(scan.lab).all(axis=1).mean()), 4),
        "virtual_cell_relief": truth.relief_report(scan, DEMO_SECTION),
    }


def _run_section(devices, site, truth, processing: Processing, out: Path, report: dict) -> None:  # type: ignore[no-untyped-def]
    """The demo section's run at its first station: 25 automatic poses, then manual ones for
    the largest holes coverage left (at least two); the head's true clearance and true
    ``T_room_head`` at each pose (by measurement id: what alignment is scored against)."""
    started = time.monotonic()
    session = RunSession.start(site, DEMO_SECTION, out / "archive", processing.hand_eye, new=True, stations=[DEMO_STATION],
                               fill_holes=DEMO_MANUAL_POSES)
    clearances: list[float] = []
    true_poses: dict[str, list] = {}

    def score(pose, folder: Path, record: dict) -> None:  # type: ignore[no-untyped-def]
        clearances.append(truth.head_clearance_mm(site))
        true_poses[folder.name] = np.round(truth.rig_pose().T_room_head, 6).tolist()
    hooks = RunHooks(confirm_platform=lambda name, where: True, after_pose=score)
    run = session.execute_on(devices, processing, hooks, at_least=2)
    station = run["stations"][0]
    report.update({"coverage": station["coverage"], "coverage_auto": station["coverage_auto"], "ik_failures": run["ik_failures"],
                   "clearance_violations": run["clearance_violations"], "measurements": run["measurements"]})
    report["stages"]["run_section"] = {**run, "automatic_poses": station["automatic"], "manual_poses": station["manual"],
                                       "clearance_required_mm": site.safety.clearance_mm,
                                       "virtual_cell_min_clearance_mm": round(min(clearances), 1),
                                       "virtual_cell_clearance_violations": sum(c < site.safety.clearance_mm for c in clearances),
                                       "virtual_cell_T_room_head": true_poses,
                                       "duration_s": round(time.monotonic() - started, 1)}


def _align_section(archive: Path, truth, report: dict) -> None:  # type: ignore[no-untyped-def]
    """The nightly job on the run's day (`cell align`, a local Dask cluster), scored against
    the virtual truth: how far apart overlapping measurements put the same surface before
    and after alignment (``rms_before_mm``, ``rms_after_mm``)."""
    started = time.monotonic()
    day = next(iter(report["stages"]["run_section"]["virtual_cell_T_room_head"]))[:8]
    with AlignmentCluster() as cluster:
        aligned = align_day(archive, day, cluster=cluster, progress=AlignProgress())
    figures = truth.alignment_scores(aligned, report["stages"]["run_section"]["virtual_cell_T_room_head"], DEMO_SECTION)
    report.update({"rms_before_mm": figures["rms_before_mm"], "rms_after_mm": figures["rms_after_mm"], "model": aligned["model"]})
    report["stages"]["align"] = {"output": aligned["output"], "workers": aligned["workers"], "stations": [
        {k: v for k, v in station.items() if k != "measurements"} for station in aligned["stations"]], **figures,
        "duration_s": round(time.monotonic() - started, 1)}


def summary_lines(report: dict) -> list[str]:
    """A few lines an operator reads at the end of the demo."""
    capture = report["stages"]["capture"]
    lines = [f"capture      {capture['capture']}  ({capture['check']['frames']} frames, "
             f"{capture['check']['bytes'] / 1e6:.0f} MB, checksums verified)"]
    for name, camera in capture["check"]["cameras"].items():
        parts = ", ".join(f"{e['exposure_ms']:g} ms: B/sigma {e['median_modulation_to_noise']:.0f}, "
                          f"{100 * e['saturated_fraction']:.1f}% saturated" for e in camera["exposures"])
        lines.append(f"{name}         {parts}")
        lines.append(f"             usable pixels: {100 * camera['usable_fraction_any_exposure']:.1f}% with HDR, "
                     f"{100 * camera['usable_fraction_best_single']:.1f}% best single exposure")
    calibration = report["stages"]["calibrate_head"]
    lines.insert(0, f"calibration  {calibration['calibration']}  ({calibration['views']} board views, "
                    f"reprojection RMS {calibration['bundle_rms_px']:.3f} px)")
    lines[1:1] = _hand_eye_lines(report["stages"]["calibrate_hand_eye"])
    decoded = report["stages"]["decode"]
    relief = decoded["virtual_cell_relief"]
    lines.append(f"scan         {decoded['scan']}  ({decoded['points']} points in {decoded['duration_s']:.1f} s)")
    lines.append(f"             against the true relief: RMS {1000 * relief['relief_rms_mm']:.0f} um, bias "
                 f"{1000 * relief['relief_mean_mm']:.0f} um, {relief['outlier_fraction']:.1e} beyond 0.2 mm; after a rigid "
                 f"fit of {1000 * relief['fit_shift_mm']:.0f} um / {relief['fit_rotation_deg']:.3f} deg (the head-frame datum): "
                 f"RMS {1000 * relief['relief_rms_fitted_mm']:.0f} um")
    colour = report["stages"]["colour_check"]
    lines.append(f"colour       held-out CIE 2017 samples {colour['heldout_mean_de2000']:.2f} mean / "
                 f"{colour['heldout_max_de2000']:.2f} max dE2000 (camera floor {colour['floor_mean_de2000']:.2f}); "
                 f"highlights {colour['specular_mean_de2000']:.2f}; overlap consistency {colour['consistency_median_de2000']:.2f}")
    lines.append(f"             by finish (highlights / consistency): {_finish_figures(colour)}"
                 + (f"; at scale {report['scale']:g}, where the chroma window mixes edges" if report.get("scale", 1.0) < 1.0 else ""))
    errors = capture["virtual_cell_pose_errors"]
    lines.append(f"pose chain   head off its believed pose by {errors['head_in_room_error_mm']:.1f} mm "
                 f"(platform {errors['platform_error_mm']:.1f} mm, arm {errors['arm_flange_error_mm']:.2f} mm, "
                 f"hand-eye {errors['hand_eye_error_mm']:.2f} mm; the platform's error is common to a platform position)")
    lines += _run_lines(report) + _align_lines(report)
    lines.append(f"report       {report['report']}  (in {report['duration_s']:.0f} s)")
    return lines


def _run_lines(report: dict) -> list[str]:
    """The section run's lines of the summary."""
    run = report["stages"]["run_section"]
    return [f"run          {run['run_id']}: {run['automatic_poses']} automatic + {run['manual_poses']} manual poses, "
            f"{report['measurements']} measurements in {run['duration_s']:.0f} s; coverage {100 * report['coverage_auto']:.1f} % "
            f"after the automatic poses, {100 * report['coverage']:.1f} % after the manual ones",
            f"             {report['ik_failures']} IK failures, {report['clearance_violations']} clearance violations; the head's "
            f"true clearance at least {run['virtual_cell_min_clearance_mm']:.0f} mm ({run['clearance_required_mm']:.0f} mm required)"]


def _align_lines(report: dict) -> list[str]:
    """The alignment's lines of the summary."""
    align = report["stages"]["align"]
    flagged, left = (sum(s[key] for s in align["stations"]) for key in ("flagged", "left_in_place"))
    return [f"alignment    {align['output']}: overlapping measurements {1000 * report['rms_before_mm']:.0f} um RMS apart before, "
            f"{1000 * report['rms_after_mm']:.0f} um after ({1000 * align['rms_after_off_surface_mm']:.0f} off the surface, "
            f"{1000 * align['rms_after_along_surface_mm']:.0f} along it; {align['pairs']} pairs, virtual truth, in the frame of the head "
            f"calibration, {1000 * align['head_datum_mm']:.0f} um / {align['head_datum_deg']:.3f} deg off the mechanical head's); "
            f"{flagged} flagged, {left} of them left where the cell put them; in {align['duration_s']:.0f} s",
            f"model        {report['model']['ply']}, {report['model']['e57']}"]


def _hand_eye_lines(hand_eye: dict) -> list[str]:
    """The hand-eye stage's lines of the summary."""
    neighbours = hand_eye["virtual_cell_neighbours"]
    return [f"hand-eye     {hand_eye['calibration']}  ({hand_eye['poses']} poses, board spread {hand_eye['board_spread_mm']:.2f} mm, "
            f"reprojection RMS {hand_eye['reprojection_rms_px']:.3f} px; against the truth "
            f"{hand_eye['virtual_cell_translation_error_mm']:.2f} mm / {hand_eye['virtual_cell_rotation_error_deg']:.3f} deg)",
            f"             neighbouring measurements before ICP: {neighbours['pre_icp_misalignment_rms_mm']:.2f} mm RMS "
            f"(nominal hand-eye {neighbours['pre_icp_misalignment_nominal_hand_eye_rms_mm']:.2f} mm; the arm alone, with the "
            f"true hand-eye, {neighbours['pre_icp_misalignment_true_hand_eye_rms_mm']:.2f} mm)"]


def _finish_figures(colour: dict) -> str:
    """Each finish's highlight and consistency figures from the colour check, e.g.
    "lacquer 1.38 / 0.59, matte - / 0.42" (- where a finish has no highlight figure)."""
    names = [key[len("consistency_"):-len("_median_de2000")] for key in colour
             if key.startswith("consistency_") and key.endswith("_median_de2000") and key != "consistency_median_de2000"]

    def specular(name: str) -> str:
        value = colour.get(f"specular_{name}_mean_de2000")
        return "-" if value is None or value != value else f"{value:.2f}"
    return ", ".join(f"{name} {specular(name)} / {colour[f'consistency_{name}_median_de2000']:.2f}" for name in names)
