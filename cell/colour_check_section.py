"""The colour check on the demo section: glossy areas under a highlight, and the same
surface point in two overlapping measurements. A verification report: it reads the
virtual cell's truth (true colours, true poses, which pixels see a glossy finish).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import colour
import numpy as np
from scipy.spatial import cKDTree

from cell.colour_lights import lights_in_head
from cell.devices.bundle import CellDevices
from cell.measure import MeasurementSettings, acquire
from cell.point_colour import scan_colour
from cell.positioning import Station, face_spot
from cell.verify import point_spacing_mm
from headdriver.calibration import HeadCalibration
from headdriver.decode import decode_capture
from headdriver.head_design import NOMINAL_HEAD
from scancolour.calibration_file import ColourCalibration

HIGHLIGHT_RATIO = 1.5
"""A glossy point is under a highlight where its brightest image, corrected for the light
received, is this many times the median of its images (or saturated)."""
OVERLAP_SPOTS_MM = ((600.0, 500.0), (660.0, 530.0))
"""Two measurements of the demo section, 60 and 30 mm apart: most of each overlaps the other."""
SAME_POINT_FRACTION = 0.5
"""Two measured points are taken as the same surface point when closer than this fraction
of the point spacing."""


MAX_QUERIES = 2_000_000
"""Points of the first measurement looked for in the second (an even subsample)."""
TRUTH_CHUNK = 1_000_000
"""Points looked up in the virtual truth at a time."""


@dataclass(frozen=True)
class SectionColour:
    """One measurement of the section, per point (n,): room points (n, 3), CIELab (n, 3),
    how many times its brightest corrected image is the median of its images, the true
    CIELab (n, 3), whether it sees a glossy finish; and the measurement's point spacing."""

    room_points: np.ndarray
    lab: np.ndarray
    highlight_lift: np.ndarray
    true_lab: np.ndarray
    glossy: np.ndarray
    spacing_mm: float


def _highlight_lift(image_signal: np.ndarray) -> np.ndarray:
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # points without usable images: NaN
        return (np.nanmax(image_signal, axis=1) / np.nanmedian(image_signal, axis=1)).astype(np.float32)


def _true_lab(truth, room_points: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.concatenate([truth.surface_lab(room_points[k:k + TRUTH_CHUNK]).astype(np.float32)
                           for k in range(0, len(room_points), TRUTH_CHUNK)])


def measure_section_colour(devices: CellDevices, truth, station: Station, head: HeadCalibration,  # type: ignore[no-untyped-def]
                           calibration: ColourCalibration, spot_mm: tuple[float, float]) -> SectionColour:
    """Measure the section at ``spot_mm`` and colour every point."""
    face_spot(devices, station, *spot_mm)
    capture = acquire(devices, MeasurementSettings())
    scan, maps = decode_capture(capture, head)
    lights = lights_in_head(devices.arm.reported_pose(), NOMINAL_HEAD.T_flange_head())
    point = scan_colour(capture, scan, calibration, head, lights, keep_signals=True)
    del capture
    lift = _highlight_lift(point.image_signal)
    T = truth.rig_pose().T_room_head
    room = (scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
    glossy = np.zeros(len(scan), dtype=bool)
    for camera in range(len(maps)):
        rows = np.flatnonzero(scan.camera == camera)
        glossy[rows] = truth.glossy_pixels(camera, station.section.name)[scan.pixel[rows, 1], scan.pixel[rows, 0]]
    return SectionColour(room, point.lab.astype(np.float32), lift, _true_lab(truth, room), glossy, point_spacing_mm(scan))


def _de2000(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.asarray(colour.delta_E(a, b, method="CIE 2000"))


def highlighted(section: SectionColour) -> np.ndarray:
    """(n,) bool: glossy points where one light's image shows a highlight."""
    return section.glossy & (section.highlight_lift > HIGHLIGHT_RATIO)


def specular_de2000(section: SectionColour) -> tuple[float, int]:
    """Mean dE2000 from the true colour over the highlighted glossy points, and their count."""
    rows = highlighted(section) & np.isfinite(section.true_lab).all(axis=1) & np.isfinite(section.lab).all(axis=1)
    return float(_de2000(section.lab[rows], section.true_lab[rows]).mean()), int(rows.sum())


def consistency_de2000(first: SectionColour, second: SectionColour) -> tuple[float, int]:
    """Median dE2000 between the colours of the same surface points in two measurements."""
    coloured = [np.isfinite(s.lab).all(axis=1) & np.isfinite(s.true_lab).all(axis=1) for s in (first, second)]
    queries = np.flatnonzero(coloured[0])
    queries = queries[:: max(1, len(queries) // MAX_QUERIES)]
    tree = cKDTree(second.room_points[coloured[1]])
    distance, index = tree.query(first.room_points[queries], distance_upper_bound=SAME_POINT_FRACTION * first.spacing_mm)
    same = np.isfinite(distance)
    a, b = first.lab[queries[same]], second.lab[coloured[1]][index[same]]
    return float(np.median(_de2000(a, b))), int(same.sum())
