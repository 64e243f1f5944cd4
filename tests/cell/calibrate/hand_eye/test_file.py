"""The saved hand-eye calibration: a round trip, and damaged files refused with a clear error."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.calibrate.hand_eye.file import HandEyeCalibration
from headdriver.calibration.file import CalibrationFileError


def _calibration() -> HandEyeCalibration:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = (
        Rotation.from_euler("xyz", [10, -20, 30], degrees=True).as_matrix(),
        [1.0, 2.0, 150.0],
    )
    return HandEyeCalibration.new(T, "head-20261218-000000", np.eye(4), {"poses": 20})


def test_round_trip(tmp_path) -> None:
    calibration = _calibration()
    loaded = HandEyeCalibration.load(calibration.save(tmp_path / "he.json"))
    assert loaded.id == calibration.id and loaded.head_calibration_id == "head-20261218-000000"
    assert np.array_equal(loaded.T_flange_head, calibration.T_flange_head) and loaded.report == {
        "poses": 20
    }
    assert not (tmp_path / "he.json.partial").exists()


@pytest.mark.parametrize(
    "damage, message",
    [
        (
            lambda d: d.update(format="scancell-head-calibration"),
            "not a scancell hand-eye calibration",
        ),
        (lambda d: d.pop("T_flange_head"), "damaged"),
        (
            lambda d: d.update(
                T_flange_head=[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
            ),
            "not a rigid",
        ),
    ],
)
def test_damaged_files_are_refused(tmp_path, damage, message: str) -> None:
    path = _calibration().save(tmp_path / "he.json")
    document = json.loads(path.read_text())
    damage(document)
    path.write_text(json.dumps(document))
    with pytest.raises(CalibrationFileError, match=message):
        HandEyeCalibration.load(path)


def test_missing_and_truncated_files(tmp_path) -> None:
    with pytest.raises(CalibrationFileError, match="cell calibrate hand-eye"):
        HandEyeCalibration.load(tmp_path / "none.json")
    path = _calibration().save(tmp_path / "he.json")
    path.write_text(path.read_text()[:40])
    with pytest.raises(CalibrationFileError, match="not valid JSON"):
        HandEyeCalibration.load(path)
