"""The colour check on the demo section: glossy areas under a highlight, and the same
surface point in two overlapping measurements. A verification report: it reads the
virtual cell's truth (true colours, true poses, which pixels see a glossy finish).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

import colour
from cell.backends import Referee
from cell.calibrate.colour import colour_settings
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.checks.verify import point_spacing_mm
from cell.devices.bundle import CellDevices
from cell.measure.acquire import acquire
from cell.measure.lights import lights_in_head
from cell.measure.point_colour import scan_colour
from cell.pose.chain import T_flange_head_of
from cell.pose.positioning import Station, face_spot
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture
from scancolour.calibration_file import ColourCalibration

HIGHLIGHT_RATIO = 1.5
"""A glossy point is under a highlight where its brightest image (its corrected green in
units of the chart's luminance, so that the lights compare) is this many times the median
of its images, or saturated."""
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
    CIELab (n, 3), the true finish (index into ``finish_names``, -1 off the section);
    and the measurement's point spacing."""

    room_points: np.ndarray
    lab: np.ndarray
    highlight_lift: np.ndarray
    true_lab: np.ndarray
    finish: np.ndarray
    finish_names: tuple[str, ...]
    spacing_mm: float

    @property
    def glossy(self) -> np.ndarray:
        """(n,) bool: the point's finish has a specular layer (anything but matte)."""
        return np.isin(self.finish, self.glossy_finishes)

    @property
    def glossy_finishes(self) -> np.ndarray:
        """Indices of the finishes other than matte."""
        return np.array([i for i, name in enumerate(self.finish_names) if name != "matte"])


def green_per_luminance(calibration: ColourCalibration, cameras: list[str]) -> np.ndarray:
    """(cameras, lights) each pair's corrected green per unit of Y on its chart (the median
    over the patches): dividing an image's corrected green by it makes the lights comparable
    (a column light's corrected signal is about 1/17 of a head light's, by its reference)."""
    return np.array(
        [
            [
                np.median(p.patch_rgb[:, 1] / p.patch_xyz[:, 1])
                for p in calibration.pairs
                if p.camera == name
            ]
            for name in cameras
        ]
    )


def _highlight_lift(
    image_signal: np.ndarray, camera: np.ndarray, green_per_y: np.ndarray
) -> np.ndarray:
    with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # points without usable images: NaN
        luminance = image_signal / green_per_y[camera]
        return (np.nanmax(luminance, axis=1) / np.nanmedian(luminance, axis=1)).astype(np.float32)


def _true_lab(referee: Referee, room_points: np.ndarray) -> np.ndarray:
    return np.concatenate(
        [
            referee.surface_lab(room_points[k : k + TRUTH_CHUNK]).astype(np.float32)
            for k in range(0, len(room_points), TRUTH_CHUNK)
        ]
    )


def measure_section_colour(
    devices: CellDevices,
    referee: Referee,
    station: Station,
    head: HeadCalibration,
    calibration: ColourCalibration,
    spot_mm: tuple[float, float],
    hand_eye: HandEyeCalibration | None = None,
) -> SectionColour:
    """Measure the section at ``spot_mm`` and colour every point (``hand_eye``: as in
    :func:`cell.checks.colour.run_colour_check`)."""
    face_spot(devices, station, *spot_mm, T_flange_head=T_flange_head_of(hand_eye))
    capture = acquire(devices, colour_settings(station.site))
    scan, maps = decode_capture(capture, head)
    lights = lights_in_head(devices.arm.reported_pose(), T_flange_head_of(hand_eye))
    point = scan_colour(capture, scan, calibration, head, lights, keep_signals=True)
    cameras = [c["name"] for c in capture.metadata["cameras"]]
    del capture
    assert point.image_signal is not None  # asked for with keep_signals
    lift = _highlight_lift(
        point.image_signal, scan.camera, green_per_luminance(calibration, cameras)
    )
    T = referee.true_T_room_head()
    room = (scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
    finish = np.full(len(scan), -1, dtype=np.int8)
    for camera in range(len(maps)):
        rows = np.flatnonzero(scan.camera == camera)
        finish[rows] = referee.finish_pixels(camera, station.section.name)[
            scan.pixel[rows, 1], scan.pixel[rows, 0]
        ]
    return SectionColour(
        room,
        point.lab.astype(np.float32),
        lift,
        _true_lab(referee, room),
        finish,
        referee.finish_names(station.section.name),
        point_spacing_mm(scan),
    )


def _de2000(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.asarray(colour.delta_E(a, b, method="CIE 2000"))


def highlighted(section: SectionColour) -> np.ndarray:
    """(n,) bool: glossy points where one light's image shows a highlight."""
    return section.glossy & (section.highlight_lift > HIGHLIGHT_RATIO)


def specular_de2000(section: SectionColour, finish: str | None = None) -> tuple[float, int]:
    """Mean dE2000 from the true colour over the highlighted glossy points (of ``finish``
    only, if named), and their count (NaN, 0 where there are none)."""
    rows = (
        highlighted(section)
        & np.isfinite(section.true_lab).all(axis=1)
        & np.isfinite(section.lab).all(axis=1)
    )
    if finish is not None:
        rows &= section.finish == section.finish_names.index(finish)
    if not rows.any():
        return float("nan"), 0
    return float(_de2000(section.lab[rows], section.true_lab[rows]).mean()), int(rows.sum())


def same_points(first: SectionColour, second: SectionColour) -> tuple[np.ndarray, np.ndarray]:
    """Row indices (m,), (m,) of the coloured points of ``first`` and ``second`` that are the
    same surface point (within SAME_POINT_FRACTION of the point spacing; at most
    MAX_QUERIES points of ``first``, evenly subsampled)."""
    coloured = [
        np.flatnonzero(np.isfinite(s.lab).all(axis=1) & np.isfinite(s.true_lab).all(axis=1))
        for s in (first, second)
    ]
    queries = coloured[0][:: max(1, len(coloured[0]) // MAX_QUERIES)]
    tree = cKDTree(second.room_points[coloured[1]])
    distance, index = tree.query(
        first.room_points[queries], distance_upper_bound=SAME_POINT_FRACTION * first.spacing_mm
    )
    same = np.isfinite(distance)
    return queries[same], coloured[1][index[same]]


def consistency_de2000(
    first: SectionColour, second: SectionColour, finish: str | None = None
) -> tuple[float, int]:
    """Median dE2000 between the colours of the same surface points in two measurements
    (of ``finish`` only, if named), and how many pairs it is over."""
    a, b = same_points(first, second)
    if finish is not None:
        keep = first.finish[a] == first.finish_names.index(finish)
        a, b = a[keep], b[keep]
    if not len(a):
        return float("nan"), 0
    return float(np.median(_de2000(first.lab[a], second.lab[b]))), int(len(a))


def finish_figures(sections: list[SectionColour]) -> dict[str, float | int]:
    """The highlight and consistency figures of each finish apart (gilding's colour is
    view-dependent, docs/decisions/0009, and must not hide in the averages):
    ``specular_<finish>_mean_de2000``, ``consistency_<finish>_median_de2000`` and their
    point counts."""
    out: dict[str, float | int] = {}
    for name in sections[0].finish_names:
        if name != "matte":
            out[f"specular_{name}_mean_de2000"], out[f"highlighted_{name}_points"] = (
                specular_de2000(sections[0], name)
            )
        out[f"consistency_{name}_median_de2000"], out[f"same_{name}_points"] = consistency_de2000(
            sections[0], sections[1], finish=name
        )
    return out
