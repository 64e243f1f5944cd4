"""The command line, end to end on the virtual cell at a small scale."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cell.archive.export import read_ply_export
from cell.archive.store import measurements, read_record
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.cli.main import main
from cell.pose.chain import T_room_head_of
from headdriver.capture_io import read_capture
from headdriver.patterns import sequence_from_list
from headdriver.scan import Scan

REPO = Path(__file__).resolve().parents[2]


def test_capture_writes_a_complete_raw_capture(tmp_path: Path) -> None:
    out = tmp_path / "capture"
    assert (
        main(["capture", "--sim", "--scale", "0.1", "--out", str(out), "--at", "300", "600"]) == 0
    )
    capture = read_capture(out)
    meta = capture.metadata
    assert len(sequence_from_list(meta["sequence"])) == 16 and meta["exposures_ms"] == [
        50.0,
        200.0,
        500.0,
    ]
    assert (
        len(capture.select(kind="fringe")) == 2 * 16 * 3
        and len(capture.select(kind="colour")) == 2 * 6 * 2
    )
    assert meta["colour_exposures_ms"] == [150.0, 600.0]
    assert sorted({r.exposure_ms for r in capture.select(kind="ambient", camera="cam1")}) == [
        150.0,
        600.0,
    ]
    image = capture.image(capture.select(camera="cam0", kind="colour")[0].file)
    assert image.shape == (270, 338) and image.dtype == np.uint16 and image.max() <= 4095
    pose = meta["pose"]
    assert (
        np.asarray(pose["T_base_flange_reported"]).shape == (4, 4)
        and len(pose["ur_pose_reported"]) == 6
    )
    assert pose["lift_height_mm"] == 700.0 and meta["spot_section_mm"] == [300.0, 600.0]
    assert pose["hand_eye_calibration_id"] is None and pose["T_flange_head_source"].startswith(
        "nominal"
    )  # none here
    assert "T_room_platform" not in pose and np.asarray(
        pose["platform"]["T_room_platform"]
    ).shape == (4, 4)
    assert np.allclose(T_room_head_of(pose), pose["T_room_head"], atol=1e-9)
    assert meta["cameras"][0]["bayer_pattern"] == "RGGB" and meta["cameras"][0]["bit_depth"] == 12


def test_capture_refuses_an_existing_folder_and_hardware(tmp_path: Path, capsys) -> None:
    (tmp_path / "taken").mkdir()
    assert main(["capture", "--sim", "--scale", "0.1", "--out", str(tmp_path / "taken")]) == 2
    assert "never overwritten" in capsys.readouterr().err
    assert main(["capture", "--scale", "0.1", "--out", str(tmp_path / "hw")]) == 2
    assert "--sim" in capsys.readouterr().err


def test_demo_writes_its_report(demo_output) -> None:
    tmp_path, result = demo_output
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    capture = report["stages"]["capture"]
    assert capture["check"]["checksums_verified"] and capture["check"]["frames"] == 2 * (
        16 * 3 + 7 * 2
    )  # fringes; ambient + 6 lights at 2 exposures
    camera = capture["check"]["cameras"]["cam0"]
    assert camera["usable_fraction_any_exposure"] >= camera["usable_fraction_best_single"] > 0.2
    errors = capture["virtual_cell_pose_errors"]
    assert 0.05 < errors["arm_flange_error_mm"] < 2.0 and errors["platform_error_mm"] > 1.0
    assert report["stages"]["calibrate_head"]["views"] >= 10
    hand_eye = report["stages"]["calibrate_hand_eye"]
    assert hand_eye["poses"] == 20 and capture["hand_eye_calibration_id"] == hand_eye["id"]
    assert (
        hand_eye["virtual_cell_translation_error_mm"] <= 0.5
        and hand_eye["virtual_cell_rotation_error_deg"] <= 0.05
    )
    assert errors["hand_eye_error_mm"] == pytest.approx(
        hand_eye["virtual_cell_translation_error_mm"], abs=1e-3
    )
    neighbours = hand_eye["virtual_cell_neighbours"]
    assert neighbours["pre_icp_misalignment_rms_mm"] <= 1.5
    # better than the nominal head design, about the arm's own error (the true hand-eye)
    assert (
        neighbours["pre_icp_misalignment_rms_mm"]
        < neighbours["pre_icp_misalignment_nominal_hand_eye_rms_mm"]
    )
    assert (
        neighbours["pre_icp_misalignment_rms_mm"]
        < 3 * neighbours["pre_icp_misalignment_true_hand_eye_rms_mm"]
    )
    # the checks that need no truth: the board holds still in the base frame to within the
    # arm's error, the images fit the solution at the detection's noise, the methods agree
    assert 0.05 < hand_eye["board_spread_mm"] < 1.5 and hand_eye["reprojection_rms_px"] < 0.2
    assert len(hand_eye["methods_agreeing"]) >= 3
    saved = HandEyeCalibration.load(hand_eye["calibration"])
    assert (
        saved.id == hand_eye["id"]
        and saved.head_calibration_id == report["stages"]["calibrate_head"]["id"]
    )
    assert np.allclose(
        saved.T_flange_head[:3, :3] @ saved.T_flange_head[:3, :3].T, np.eye(3), atol=1e-9
    )
    decoded = report["stages"]["decode"]
    assert decoded["points"] > 100_000 and Path(decoded["scan"]).is_file()
    assert decoded["virtual_cell_relief"]["relief_rms_mm"] < 0.1
    assert decoded["coloured_fraction"] > 0.99
    assert Scan.load_ply(decoded["scan"]).lab is not None
    assert len(report["stages"]["calibrate_colour"]["pairs"]) == 12
    assert report["stages"]["colour_check"]["heldout_mean_de2000"] < 2.0
    assert "report.json" in result.stdout and "held-out CIE 2017" in result.stdout
    assert (
        "gilt" in result.stdout.split("by finish")[1]
    )  # gilt is reported apart, never hidden in an average
    # the section run: 25 automatic poses at one station, then manual ones for the holes left
    run = report["stages"]["run_section"]
    assert run["automatic_poses"] == 25 and run["manual_poses"] >= 2
    assert report["measurements"] == run["automatic_poses"] + run["manual_poses"] - run["failed"]
    assert report["coverage"] >= 0.97 and report["coverage"] >= report["coverage_auto"] > 0.9
    assert report["ik_failures"] == 0 and report["clearance_violations"] == 0
    assert (
        run["virtual_cell_clearance_violations"] == 0
        and run["virtual_cell_min_clearance_mm"] >= 150.0
    )
    assert len(measurements(tmp_path / "archive")) == run["automatic_poses"] + run["manual_poses"]
    assert sorted(run["virtual_cell_T_room_head"]) == sorted(
        f.name for f in measurements(tmp_path / "archive")
    )
    # the nightly alignment of the run's day: new nodes beside the originals, the model with the
    # aligned poses
    align = report["stages"]["align"]
    aligned = {
        p.parent.name: read_record(p.parent)
        for p in Path(align["output"]).rglob("measurement.json")
    }
    assert sorted(aligned) == sorted(run["virtual_cell_T_room_head"]) and align["pairs"] >= 20
    assert 0.0 < report["rms_before_mm"] < 0.5 and 0.0 < report["rms_after_mm"] < 0.5
    _, poses = read_ply_export(Path(report["model"]["ply"]))
    assert {name: T.tolist() for name, T in poses.values()} == {
        name: r["pose"]["T_room_head"] for name, r in aligned.items()
    }
    assert Path(report["model"]["e57"]).stat().st_size > 1_000_000 and "alignment" in result.stdout


def test_decode_a_capture_folder_from_disk(tmp_path: Path, capsys) -> None:
    """`cell decode` needs only the folder and a calibration file (here the virtual head's own)."""
    from cell.measure.capture import CaptureRequest, take_capture
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site
    from headdriver.calibration.file import HeadCalibration

    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=0.1, seed=4)
    devices.connect()
    _, folder = take_capture(
        devices, site, CaptureRequest("north-panel-A", None, None, tmp_path / "c"), source="virtual"
    )
    head = truth.head
    calibration = HeadCalibration(
        "virtual-truth", head.cameras, head.T_head_cams, head.projector
    ).save(tmp_path / "head.json")
    assert (
        main(
            [
                "decode",
                str(folder),
                "--calibration",
                str(calibration),
                "--out",
                str(tmp_path / "scan.ply"),
            ]
        )
        == 0
    )
    scan = Scan.load_ply(tmp_path / "scan.ply")
    assert len(scan) > 20_000 and np.isfinite(scan.points).all()
    assert 400 < np.median(scan.points[:, 2]) < 600  # the wall, about the working distance away
    assert (
        main(
            [
                "decode",
                str(folder),
                "--calibration",
                str(tmp_path / "none.json"),
                "--out",
                str(tmp_path / "x.ply"),
            ]
        )
        == 2
    )
    assert "no such calibration file" in capsys.readouterr().err
