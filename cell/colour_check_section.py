"""The colour check on the demo section: glossy areas under a highlight, and the same
surface point in two overlapping measurements. A verification report: it reads the
virtual cell's truth (true colours, true poses, which pixels see a glossy finish).
"""

from __future__ import annotations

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

HIGHLIGHT_L = 10.0
"""A glossy point is under a highlight where its brightest image is this much lighter (L*)
than the median of its images."""
OVERLAP_SPOTS_MM = ((600.0, 500.0), (660.0, 530.0))
"""Two measurements of the demo section, 60 and 30 mm apart: most of each overlaps the other."""
SAME_POINT_FRACTION = 0.5
"""Two measured points are taken as the same surface point when closer than this fraction
of the point spacing."""


@dataclass(frozen=True)
class SectionColour:
    """One measurement of the section: room points (n, 3), CIELab (n, 3), each image's
    CIELab (n, k, 3), true CIELab (n, 3), whether each point sees a glossy finish (n,), and
    the measurement's point spacing."""

    room_points: np.ndarray
    lab: np.ndarray
    image_lab: np.ndarray
    true_lab: np.ndarray
    glossy: np.ndarray
    spacing_mm: float


def measure_section_colour(devices: CellDevices, truth, station: Station, head: HeadCalibration,  # type: ignore[no-untyped-def]
                           calibration: ColourCalibration, spot_mm: tuple[float, float]) -> SectionColour:
    """Measure the section at ``spot_mm`` and colour every point."""
    face_spot(devices, station, *spot_mm)
    capture = acquire(devices, MeasurementSettings())
    scan, maps = decode_capture(capture, head)
    lights = lights_in_head(devices.arm.reported_pose(), NOMINAL_HEAD.T_flange_head())
    point = scan_colour(capture, scan, calibration, head, lights, keep_images=True)
    T = truth.rig_pose().T_room_head
    room = scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    glossy = np.zeros(len(scan), dtype=bool)
    for camera in range(len(maps)):
        rows = np.flatnonzero(scan.camera == camera)
        glossy[rows] = truth.glossy_pixels(camera, station.section.name)[scan.pixel[rows, 1], scan.pixel[rows, 0]]
    return SectionColour(room, point.lab, point.image_lab, truth.surface_lab(room), glossy, point_spacing_mm(scan))


def _de2000(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.asarray(colour.delta_E(a, b, method="CIE 2000"))


def highlighted(section: SectionColour) -> np.ndarray:
    """(n,) bool: glossy points where one light's image shows a highlight."""
    lightness = section.image_lab[..., 0]
    with np.errstate(invalid="ignore"), np.testing.suppress_warnings() as quiet:
        quiet.filter(RuntimeWarning)
        lift = np.nanmax(lightness, axis=1) - np.nanmedian(lightness, axis=1)
    return section.glossy & (lift > HIGHLIGHT_L)


def specular_de2000(section: SectionColour) -> tuple[float, int]:
    """Mean dE2000 from the true colour over the highlighted glossy points, and their count."""
    rows = highlighted(section) & np.isfinite(section.true_lab).all(axis=1) & np.isfinite(section.lab).all(axis=1)
    return float(_de2000(section.lab[rows], section.true_lab[rows]).mean()), int(rows.sum())


def consistency_de2000(first: SectionColour, second: SectionColour) -> tuple[float, int]:
    """Median dE2000 between the colours of the same surface points in two measurements."""
    coloured = [np.isfinite(s.lab).all(axis=1) & np.isfinite(s.true_lab).all(axis=1) for s in (first, second)]
    tree = cKDTree(second.room_points[coloured[1]])
    distance, index = tree.query(first.room_points[coloured[0]], distance_upper_bound=SAME_POINT_FRACTION * first.spacing_mm)
    same = np.isfinite(distance)
    a, b = first.lab[coloured[0]][same], second.lab[coloured[1]][index[same]]
    return float(np.median(_de2000(a, b))), int(same.sum())
