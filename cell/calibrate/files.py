"""Where the calibration files are by default, and loading them with errors that say which
command makes a missing one. The head calibration is the anchor: the hand-eye and colour
calibrations live beside it."""

from __future__ import annotations

import sys
from pathlib import Path

from cell.calibrate.hand_eye.file import DEFAULT_NAME as HAND_EYE_NAME
from cell.calibrate.hand_eye.file import HandEyeCalibration
from headdriver.calibration.file import CalibrationFileError, HeadCalibration

HEAD_NAME = "head-calibration.json"
COLOUR_NAME = "colour-calibration.json"


def head_calibration(path: Path, why: str = "colour is measured through it") -> HeadCalibration:
    """The head calibration at ``path``; CalibrationFileError saying how to make one if there is
    none."""
    if not path.is_file():
        raise CalibrationFileError(
            f"{path}: no head calibration there; {why}. Run `cell calibrate head` first "
            "(with --sim on the virtual cell), or pass --calibration FILE"
        )
    return HeadCalibration.load(path)


def hand_eye_calibration(
    path: Path | None, default: Path | None = None
) -> HandEyeCalibration | None:
    """The hand-eye calibration at ``path``; where None, the one at ``default`` (default
    hand-eye-calibration.json here) if it exists, else None (the nominal design; said on stderr)."""
    default = Path(HAND_EYE_NAME) if default is None else default
    if path is None and not default.is_file():
        print(
            f"no {default}: using the nominal head design for the head on the flange "
            "(run `cell calibrate hand-eye`)",
            file=sys.stderr,
        )
        return None
    return HandEyeCalibration.load(path or default)


def hand_eye_beside(head_path: Path) -> HandEyeCalibration | None:
    """hand-eye-calibration.json beside the head calibration, if it is there (else None: the
    nominal design, said on stderr)."""
    return hand_eye_calibration(None, head_path.with_name(HAND_EYE_NAME))


def colour_beside(head_path: Path) -> Path:
    """Where the colour calibration of the head calibration at ``head_path`` lives by default."""
    return head_path.with_name(COLOUR_NAME)
