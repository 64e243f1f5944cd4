"""`cell calibrate head --sim`: the virtual head's optics and layout found from images alone."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.cli.main import main
from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.positioning import Station, face_spot
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.parse import load_site
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture

REPO = Path(__file__).resolve().parents[2]
SCALE, SEED = 0.15, 2026


@pytest.fixture(scope="module")
def calibrated(demo_output) -> tuple[Path, dict]:
    """The head calibration `cell demo` made (12 board views at scale 0.15, the default seed)
    and its report."""
    out, result = demo_output
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "report.json").read_text())["stages"]["calibrate_head"]
    return Path(report["calibration"]), report


def test_calibrated_head_is_close_to_the_head_as_built(calibrated) -> None:
    out, report = calibrated
    assert report["views"] >= 10 and report["bundle_rms_px"] < 0.15
    calibration = HeadCalibration.load(out)
    assert calibration.camera_serials == ("VCAM-2026-0", "VCAM-2026-1")
    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=SCALE, seed=SEED)  # the same virtual head
    head = truth.head
    for estimated, true in zip(calibration.cameras, head.cameras, strict=True):
        true = true.resampled(estimated.width, estimated.height)
        assert abs(estimated.fx / true.fx - 1) < 1e-3 and abs(estimated.cx - true.cx) < 3.0
    for estimated, true in zip(calibration.T_head_cams, head.T_head_cams, strict=True):
        delta = np.linalg.inv(true) @ estimated
        assert (
            np.linalg.norm(delta[:3, 3]) < 0.5
            and np.degrees(Rotation.from_matrix(delta[:3, :3]).magnitude()) < 0.1
        )
    # decoding with it: the wall comes out close to its true relief (the limit at this scale is
    # the calibration's noise; tests/virtual_cell/test_decode.py checks the decoder itself)
    devices.connect()
    station = Station.first_of(site, "north-panel-A")
    from cell.pose.positioning import set_up

    set_up(devices, station)
    face_spot(devices, station, 600.0, 500.0)
    scan, _ = decode_capture(acquire(devices, MeasurementSettings(colour_lights=())), calibration)
    T = truth.rig_pose().T_room_head
    distance = truth.room.sections["north-panel-A"].surface_distance(
        scan.points.astype(float) @ T[:3, :3].T + T[:3, 3]
    )
    rms = np.sqrt(np.mean(distance**2))
    assert rms < 0.1 and np.mean(np.abs(distance) > 0.5) < 1e-3, rms


def test_verify_with_the_estimated_calibration(calibrated, capsys) -> None:
    """`cell verify --sim --json` with the calibration found from images: one JSON object
    with every figure, the lengths on the certified artefacts within the targets."""
    out, _ = calibrated
    capsys.readouterr()
    assert (
        main(
            [
                "verify",
                "--sim",
                "--json",
                "--scale",
                str(SCALE),
                "--seed",
                str(SEED),
                "--calibration",
                str(out),
            ]
        )
        == 0
    )
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    keys = {
        "scale",
        "probing_form_mm",
        "probing_size_mm",
        "sphere_spacing_mm",
        "flatness_mm",
        "relief_rms_mm",
        "outlier_fraction",
        "point_spacing_mm",
        "noise_floor_ratio",
        "valid_fraction_hdr",
        "valid_fraction_best_single",
    }
    assert keys <= set(figures) and figures["scale"] == SCALE
    assert figures["probing_size_mm"] <= 0.05 and figures["sphere_spacing_mm"] <= 0.05
    assert figures["valid_fraction_hdr"] > figures["valid_fraction_best_single"]


def test_verify_refuses_another_heads_calibration(calibrated, capsys) -> None:
    out, _ = calibrated
    assert (
        main(
            [
                "verify",
                "--sim",
                "--json",
                "--scale",
                "0.1",
                "--seed",
                "10",
                "--calibration",
                str(out),
            ]
        )
        == 2
    )
    assert "VCAM-2026-0" in capsys.readouterr().err
