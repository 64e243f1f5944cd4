"""The head calibration: both cameras and the projector, and where the cameras sit in the
``head`` frame (the projector's). Saved as versioned JSON with an id that every scan records.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import cast

import numpy as np

from headdriver.camera_model import CameraModel
from headdriver.json_files import read_json, write_json_atomic

FORMAT_NAME = "scancell-head-calibration"
FORMAT_VERSION = 1


class CalibrationFileError(ValueError):
    """A calibration file is missing, of another format or version, or damaged."""


@dataclass(frozen=True)
class HeadCalibration:
    """Intrinsics and extrinsics of one head; ``report`` holds per-device residuals.

    ``head`` is the projector's frame (origin at its optical centre); ``T_head_cams[i]``
    (4, 4) mm maps camera i's frame to it. Models are stored at the resolution they were
    calibrated at (:meth:`for_sensor` gives them at another).
    """

    id: str
    cameras: tuple[CameraModel, CameraModel]
    T_head_cams: tuple[np.ndarray, np.ndarray]
    projector: CameraModel
    report: dict = field(default_factory=dict)
    camera_serials: tuple[str, ...] = ()
    """The serial numbers of the cameras it was made with (empty: unknown, not checked)."""
    _resampled: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def for_sensor(self, camera: int, width: int, height: int) -> CameraModel:
        """Camera ``camera``'s model for images of ``width`` x ``height``: a capture taken at
        another resolution than the calibration's (the virtual cell's reduced scales) uses the
        same optics resampled; one that is not a uniform scaling is refused."""
        model = self.cameras[camera]
        if (model.width, model.height) == (width, height):
            return model
        if abs(width / model.width - height / model.height) > 2.0 / min(width, height):
            raise CalibrationFileError(
                f"calibration {self.id}: camera {camera} is {model.width}x{model.height}; "
                f"images of {width}x{height} are not a uniform scaling of it. "
                "Calibrate at this resolution."
            )
        key = (camera, width, height)
        if key not in self._resampled:
            self._resampled[key] = model.resampled(width, height)
        return self._resampled[key]

    def save(self, path: Path | str) -> Path:
        """Write the calibration to ``path`` (atomically); returns the path."""
        path = Path(path)
        document = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "id": self.id,
            "cameras": [c.to_dict() for c in self.cameras],
            "T_head_cams": [np.asarray(T).tolist() for T in self.T_head_cams],
            "projector": self.projector.to_dict(),
            "report": self.report,
            "camera_serials": list(self.camera_serials),
        }
        return write_json_atomic(path, document)

    @classmethod
    def load(cls, path: Path | str) -> HeadCalibration:
        """The calibration :meth:`save` wrote to ``path``; CalibrationFileError if it is
        missing, of another format or version, or damaged."""
        path = Path(path)
        document = read_json(
            path,
            CalibrationFileError,
            missing="no such calibration file; run `cell calibrate head` first",
            damaged="restore the file from a copy",
        )
        if document.get("format") != FORMAT_NAME or document.get("version") != FORMAT_VERSION:
            raise CalibrationFileError(
                f"{path}: not a scancell head calibration version {FORMAT_VERSION} "
                f"(format {document.get('format')!r}, version {document.get('version')!r})"
            )
        return cls(
            document["id"],
            cast(
                "tuple[CameraModel, CameraModel]",
                tuple(CameraModel.from_dict(c) for c in document["cameras"]),
            ),
            cast(
                "tuple[np.ndarray, np.ndarray]",
                tuple(np.array(T, dtype=np.float64) for T in document["T_head_cams"]),
            ),
            CameraModel.from_dict(document["projector"]),
            document.get("report", {}),
            tuple(document.get("camera_serials", ())),
        )

    def check_cameras(self, serials: tuple[str, ...]) -> None:
        """Refuse images from other cameras than the calibrated ones (when both are known)."""
        known = all(s and s != "unknown" for s in serials)
        if self.camera_serials and known and tuple(serials) != self.camera_serials:
            raise CalibrationFileError(
                f"calibration {self.id} was made with cameras "
                f"{', '.join(self.camera_serials)}, but these images come "
                f"from {', '.join(serials)}: use this head's calibration, "
                "or run `cell calibrate head` for it"
            )


def new_calibration_id(prefix: str = "head") -> str:
    """A calibration id: ``head-YYYYMMDD-HHMMSS`` (UTC)."""
    return f"{prefix}-{datetime.now(UTC).strftime('%Y%m%d-%H%M%S')}"
