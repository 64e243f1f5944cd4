"""The colour calibration: one model per camera and light, saved as a versioned file with an
id beside the head calibration it was measured with. It keeps what the models were fitted
from, so a model can be refitted or audited decades later without the chart.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np

from scancolour.models import ColourModel, FitReport

FORMAT_NAME = "scancell-colour-calibration"
FORMAT_VERSION = 1


class ColourCalibrationError(ValueError):
    """A colour calibration file is missing, unreadable or of another format."""


def _report_to_dict(report: FitReport) -> dict[str, Any]:
    """Strict JSON: the NaN of a skipped form becomes null."""
    return {
        k: (None if isinstance(v, float) and not np.isfinite(v) else v)
        for k, v in report.__dict__.items()
    }


def _report_from_dict(d: dict[str, Any]) -> FitReport:
    return FitReport(
        **cast("dict[str, Any]", {k: (float("nan") if v is None else v) for k, v in d.items()})
    )


@dataclass(frozen=True)
class PairCalibration:
    """The model of one camera and light, what it was fitted from, and the selection
    report. ``patch_rgb`` (k, 3): corrected linear RGB of the chart's k patches;
    ``patch_xyz`` (k, 3) their reference XYZ (D65, 2 deg, 0-1); ``chart_irradiance`` the
    light's median relative irradiance on the chart (how well it reaches where it was
    calibrated; see :mod:`scancolour.point_colour_reference`)."""

    camera: str
    light: str
    model: ColourModel
    reports: tuple[FitReport, ...]
    patch_rgb: np.ndarray
    patch_xyz: np.ndarray
    chart_irradiance: float

    @property
    def selected(self) -> FitReport:
        return next(r for r in self.reports if r.form_name == self.model.form.name)

    def to_dict(self) -> dict[str, Any]:
        return {
            "camera": self.camera,
            "light": self.light,
            "model": self.model.to_dict(),
            "reports": [_report_to_dict(r) for r in self.reports],
            "patch_rgb": self.patch_rgb.tolist(),
            "patch_xyz": self.patch_xyz.tolist(),
            "chart_irradiance": self.chart_irradiance,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PairCalibration:
        reports = tuple(_report_from_dict(r) for r in d["reports"])
        return cls(
            str(d["camera"]),
            str(d["light"]),
            ColourModel.from_dict(d["model"]),
            reports,
            np.asarray(d["patch_rgb"], dtype=np.float64),
            np.asarray(d["patch_xyz"], dtype=np.float64),
            float(d["chart_irradiance"]),
        )


@dataclass(frozen=True)
class ColourCalibration:
    """Every camera-light pair's model. ``reference_distance_mm``: the light geometry the
    corrected RGB refers to (see :mod:`scancolour.lighting`)."""

    id: str
    head_calibration_id: str
    chart: str
    illuminant: str
    observer: str
    reference_distance_mm: float
    pairs: tuple[PairCalibration, ...]

    def pair(self, camera: str, light: str) -> PairCalibration:
        for p in self.pairs:
            if (p.camera, p.light) == (camera, light):
                return p
        raise ColourCalibrationError(
            f"colour calibration {self.id} has no model for {camera} under {light}: "
            "recalibrate colour with this head and its lights (cell calibrate colour)"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "id": self.id,
            "head_calibration_id": self.head_calibration_id,
            "chart": self.chart,
            "illuminant": self.illuminant,
            "observer": self.observer,
            "reference_distance_mm": self.reference_distance_mm,
            "pairs": [p.to_dict() for p in self.pairs],
        }

    def save(self, path: Path | str) -> None:
        """Write atomically (a temporary file renamed into place)."""
        path = Path(path)
        temporary = path.with_name(path.name + ".partial")
        temporary.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False))
        os.replace(temporary, path)

    @classmethod
    def load(cls, path: Path | str) -> ColourCalibration:
        path = Path(path)
        if not path.is_file():
            raise ColourCalibrationError(
                f"{path}: no colour calibration there; run `cell calibrate colour` first"
            )
        try:
            d = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise ColourCalibrationError(
                f"{path}: not a readable colour calibration ({error})"
            ) from None
        if d.get("format") != FORMAT_NAME or d.get("version") != FORMAT_VERSION:
            raise ColourCalibrationError(
                f"{path}: format {d.get('format')!r} version {d.get('version')!r}; "
                f"expected {FORMAT_NAME!r} version {FORMAT_VERSION}"
            )
        try:
            pairs = tuple(PairCalibration.from_dict(p) for p in d["pairs"])
            return cls(
                str(d["id"]),
                str(d["head_calibration_id"]),
                str(d["chart"]),
                str(d["illuminant"]),
                str(d["observer"]),
                float(d["reference_distance_mm"]),
                pairs,
            )
        except (KeyError, TypeError, ValueError) as error:
            raise ColourCalibrationError(f"{path}: corrupt colour calibration ({error})") from None
