"""The hand-eye calibration as saved: ``T_flange_head`` with its id, the head calibration it
was made with, and its report. Versioned JSON beside the head calibration; every
measurement's pose record names the id (so its ``T_room_head`` can be recomputed when a
calibration is redone)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from headdriver.calibration.file import CalibrationFileError, new_calibration_id
from headdriver.json_files import read_json, write_json_atomic

FORMAT_NAME = "scancell-hand-eye-calibration"
FORMAT_VERSION = 1
DEFAULT_NAME = "hand-eye-calibration.json"
"""File name beside the head calibration."""


@dataclass(frozen=True)
class HandEyeCalibration:
    """``T_flange_head`` (4, 4) float64 mm: the head frame (the projector's) in the flange
    frame; ``head_calibration_id``: the head calibration whose frame it is; ``T_base_board``
    (4, 4): where the board stood, in the base frame; ``report``: residuals and checks."""

    id: str
    T_flange_head: np.ndarray
    head_calibration_id: str
    T_base_board: np.ndarray
    report: dict = field(default_factory=dict)

    @classmethod
    def new(
        cls,
        T_flange_head: np.ndarray,
        head_calibration_id: str,
        T_base_board: np.ndarray,
        report: dict,
    ) -> HandEyeCalibration:
        return cls(
            new_calibration_id("hand-eye"),
            np.array(T_flange_head, dtype=np.float64),
            head_calibration_id,
            np.array(T_base_board, dtype=np.float64),
            dict(report),
        )

    def save(self, path: Path | str) -> Path:
        """Written atomically (a partial file, then renamed); returns the path."""
        path = Path(path)
        document = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "id": self.id,
            "head_calibration_id": self.head_calibration_id,
            "T_flange_head": self.T_flange_head.tolist(),
            "T_base_board": self.T_base_board.tolist(),
            "report": self.report,
        }
        return write_json_atomic(path, document)

    @classmethod
    def load(cls, path: Path | str) -> HandEyeCalibration:
        path = Path(path)
        document = read_json(
            path,
            CalibrationFileError,
            missing="no hand-eye calibration there; run `cell calibrate hand-eye` first",
            damaged="restore the file from a copy or calibrate again",
        )
        if document.get("format") != FORMAT_NAME or document.get("version") != FORMAT_VERSION:
            raise CalibrationFileError(
                f"{path}: not a scancell hand-eye calibration version {FORMAT_VERSION} (format "
                f"{document.get('format')!r}, version {document.get('version')!r})"
            )
        try:
            T_flange_head, T_base_board = (
                np.array(document[k], dtype=np.float64) for k in ("T_flange_head", "T_base_board")
            )
            calibration = cls(
                str(document["id"]),
                T_flange_head,
                str(document["head_calibration_id"]),
                T_base_board,
                dict(document.get("report", {})),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise CalibrationFileError(
                f"{path}: damaged hand-eye calibration ({exc!r}); restore it from a copy or "
                f"calibrate again"
            ) from None
        _check_rigid(path, calibration.T_flange_head)
        return calibration


def _check_rigid(path: Path, T: np.ndarray) -> None:
    if (
        T.shape != (4, 4)
        or not np.all(np.isfinite(T))
        or not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)
        or not np.allclose(T[3], [0, 0, 0, 1])
    ):
        raise CalibrationFileError(
            f"{path}: T_flange_head is not a rigid 4 x 4 transform; restore the file or calibrate "
            f"again"
        )
