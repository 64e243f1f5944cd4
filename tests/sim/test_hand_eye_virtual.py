"""`cell calibrate hand-eye --sim --json`: the virtual head's true pose on the flange, found
from board images and the arm's reported poses (the arm off by its real absolute error)."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from cell.cli import main
from cell.hand_eye_file import HandEyeCalibration
from headdriver.calibration import HeadCalibration

SCALE = 0.2


@pytest.fixture(scope="module")
def hand_eye(calibrated_head, tmp_path_factory) -> tuple[dict, HandEyeCalibration]:
    head_file, _ = calibrated_head
    out = tmp_path_factory.mktemp("hand-eye") / "hand-eye.json"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["calibrate", "hand-eye", "--sim", "--json", "--scale", str(SCALE), "--seed", "9",
                     "--calibration", str(head_file), "--out", str(out)]) == 0
    lines = printed.getvalue().strip().splitlines()
    assert len(lines) == 1  # one JSON object on one line
    return json.loads(lines[0]), HandEyeCalibration.load(out)


def test_hand_eye_meets_its_targets_with_20_poses(hand_eye) -> None:
    figures, _ = hand_eye
    assert figures["poses"] == 20
    assert figures["translation_error_mm"] <= 0.5 and figures["rotation_error_deg"] <= 0.05, figures
    # the checks that need no truth: the board holds still in the base frame to within the
    # arm's error, and the images fit the solution at the detection's noise
    assert 0.05 < figures["board_spread_mm"] < 1.5
    assert figures["reprojection_rms_px"] < 0.2
    assert len(figures["methods_agreeing"]) >= 3


def test_neighbours_before_icp_are_within_the_arms_error(hand_eye) -> None:
    """Neighbouring measurements at one platform position and lift height: at most 1.5 mm
    apart before ICP with the calibration, about the arm's own error (the true hand-eye), and
    better than with the nominal head design."""
    figures, _ = hand_eye
    misalignment = figures["pre_icp_misalignment_rms_mm"]
    assert misalignment <= 1.5
    assert misalignment < figures["pre_icp_misalignment_nominal_hand_eye_rms_mm"]
    assert misalignment < 3 * figures["pre_icp_misalignment_true_hand_eye_rms_mm"]


def test_saved_calibration_names_its_head_calibration(hand_eye, calibrated_head) -> None:
    figures, calibration = hand_eye
    head = HeadCalibration.load(calibrated_head[0])
    assert calibration.head_calibration_id == head.id == figures["head_calibration_id"]
    assert calibration.id == figures["id"] and calibration.id.startswith("hand-eye-")
    R = calibration.T_flange_head[:3, :3]
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-9)


def test_without_a_head_calibration_it_says_what_to_run(tmp_path, capsys) -> None:
    assert main(["calibrate", "hand-eye", "--sim", "--scale", "0.1", "--calibration", str(tmp_path / "none.json")]) == 2
    assert "cell calibrate head" in capsys.readouterr().err
