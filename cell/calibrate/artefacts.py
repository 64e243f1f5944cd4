"""Calibration and test artefacts as their certificates describe them, so processing code may use
them; the virtual cell builds its physical twins from the same specifications. Millimetres. Flat
artefacts use OpenCV's board frame: front face z = 0, x to the right, y down, z into the artefact.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

import colour


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco calibration board (OpenCV layout); frame origin at the top-left corner of the
    chessboard, so ``board().getChessboardCorners()`` are its corners in this frame. At
    400 x 300 mm it is larger than the head's field (about 305 x 245 mm), so its corners
    reach every part of the images, which the distortion models need."""

    squares_x: int = 20
    squares_y: int = 15
    square_mm: float = 20.0
    marker_mm: float = 15.0
    dictionary: int = cv2.aruco.DICT_5X5_250
    thickness_mm: float = 8.0

    @property
    def size_mm(self) -> tuple[float, float]:
        return self.squares_x * self.square_mm, self.squares_y * self.square_mm

    def board(self) -> cv2.aruco.CharucoBoard:
        return cv2.aruco.CharucoBoard(
            (self.squares_x, self.squares_y),
            self.square_mm,
            self.marker_mm,
            cv2.aruco.getPredefinedDictionary(self.dictionary),
        )


@dataclass(frozen=True)
class PatchChartSpec:
    """A chart of colour patches in a grid on a black matte surround; frame origin at the
    chart's top-left corner.

    ``spectra`` (k, 81) reflectances on 380-780 nm / 5 nm (the chart's reference data),
    patches in row-major order, ``columns`` per row.
    """

    name: str
    names: tuple[str, ...]
    spectra: np.ndarray
    columns: int
    patch_mm: float = 40.0
    gap_mm: float = 6.0
    border_mm: float = 10.0

    @property
    def rows(self) -> int:
        return -(-len(self.names) // self.columns)

    @property
    def size_mm(self) -> tuple[float, float]:
        pitch = self.patch_mm + self.gap_mm
        return (
            2 * self.border_mm + self.columns * pitch - self.gap_mm,
            2 * self.border_mm + self.rows * pitch - self.gap_mm,
        )

    def patch_centre_mm(self, index: int) -> tuple[float, float]:
        """Centre (x, y) of patch ``index`` in the chart frame."""
        pitch = self.patch_mm + self.gap_mm
        row, column = divmod(index, self.columns)
        return (
            self.border_mm + column * pitch + self.patch_mm / 2,
            self.border_mm + row * pitch + self.patch_mm / 2,
        )


def colorchecker_spec() -> PatchChartSpec:
    """The X-Rite ColorChecker Classic's 24 patches (6 x 4) with colour-science's
    'ColorChecker N Ohta' reference spectra, at the size of the Passport's Classic target
    (135 x 93 mm): the full-size chart (279 x 216 mm) is larger than the head's measurement
    field at its working distance (about 250 x 180 mm)."""
    shape = colour.SpectralShape(380, 780, 5)
    sds = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    names = tuple(sds.keys())
    spectra = np.stack([np.asarray(sds[n].copy().align(shape).values) for n in names])
    return PatchChartSpec(
        "ColorChecker Classic (Passport size)",
        names,
        spectra,
        columns=6,
        patch_mm=18.0,
        gap_mm=3.0,
        border_mm=6.0,
    )


def cie2017_sample_specs() -> tuple[PatchChartSpec, PatchChartSpec]:
    """The 99 CIE 2017 colour-fidelity samples (CIE 224:2017) as two charts of 50 and 49
    patches (10 x 5, 208 x 108 mm each): reflectances that are not on the ColorChecker, for
    checking colour models on colours they were not fitted on."""
    from colour.quality.cfi2017 import load_TCS_CIE2017

    samples = load_TCS_CIE2017(colour.SpectralShape(380, 780, 5))
    spectra, names = (
        np.asarray(samples.values, dtype=np.float64).T,
        tuple(str(n) for n in samples.labels),
    )
    first, second = (
        PatchChartSpec(
            f"CIE 2017 samples {k + 1} of 2",
            names[50 * k : 50 * (k + 1)],
            spectra[50 * k : 50 * (k + 1)],
            columns=10,
            patch_mm=16.0,
            gap_mm=4.0,
            border_mm=6.0,
        )
        for k in range(2)
    )
    return first, second


@dataclass(frozen=True)
class SphereSpec:
    """A matte sphere (VDI/VDE 2634-2 probing error); certified diameter. Frame origin: centre."""

    diameter_mm: float = 25.4012
    uncertainty_mm: float = 0.0015


@dataclass(frozen=True)
class BallBarSpec:
    """Two matte spheres on a bar (VDI/VDE 2634-2 sphere-spacing error); certified centre
    distance and diameters. Frame origin: the middle of the bar, x along it."""

    distance_mm: float = 200.0031
    diameter_mm: float = 25.3998
    uncertainty_mm: float = 0.0020


@dataclass(frozen=True)
class PlaneSpec:
    """A matte flat plate (VDI/VDE 2634-2 flatness); certified flatness. Frame origin: the
    centre of its measured face, x along its length."""

    length_mm: float = 280.0
    width_mm: float = 60.0
    flatness_mm: float = 0.002
