"""`cell calibrate hand-eye --sim`: what it says without a head calibration. Its figures
(the virtual head's true pose on the flange found from board images and the arm's reported
poses, the checks without truth, the neighbours before ICP, the saved file) are asserted on
`cell demo`'s hand-eye stage (tests/virtual_cell/test_cli.py), which runs the same job."""

from __future__ import annotations

import json

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.cli.main import main


def test_without_a_head_calibration_it_says_what_to_run(tmp_path, capsys) -> None:
    assert (
        main(
            [
                "calibrate",
                "hand-eye",
                "--sim",
                "--scale",
                "0.1",
                "--calibration",
                str(tmp_path / "none.json"),
            ]
        )
        == 2
    )
    assert "cell calibrate head" in capsys.readouterr().err


def test_the_command_prints_one_json_line_and_saves_a_linked_calibration(
    run_calibrations, tmp_path, capsys
) -> None:
    """The command's contract, cheaply (scale 0.1, 8 poses: too coarse for the targets, which
    the demo's stage meets): one JSON line, the file saved with its head calibration's id,
    the figures with and without truth, and a rotation that is one."""
    out = tmp_path / "hand-eye.json"
    assert (
        main(
            [
                "calibrate",
                "hand-eye",
                "--sim",
                "--json",
                "--scale",
                "0.1",
                "--seed",
                "4",
                "--poses",
                "8",
                "--calibration",
                str(run_calibrations / "head-calibration.json"),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    figures = json.loads(lines[0])
    saved = HandEyeCalibration.load(out)
    assert (
        saved.id == figures["id"]
        and saved.head_calibration_id == figures["head_calibration_id"] == "virtual-truth"
    )
    assert figures["translation_error_mm"] < 2.0 and figures["rotation_error_deg"] < 0.3
    assert (
        figures["pre_icp_misalignment_rms_mm"]
        < figures["pre_icp_misalignment_nominal_hand_eye_rms_mm"]
    )
    assert np.allclose(
        saved.T_flange_head[:3, :3] @ saved.T_flange_head[:3, :3].T, np.eye(3), atol=1e-9
    )
