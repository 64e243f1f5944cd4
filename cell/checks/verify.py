"""`cell verify --sim`: an acceptance test in the manner of VDI/VDE 2634 part 2. The artefacts'
certified dimensions are all the evaluation knows; only the demo section's scan is scored against
the virtual truth.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from cell.backends import Referee, Stagehand
from cell.calibrate.artefacts import BallBarSpec, PlaneSpec, SphereSpec
from cell.devices.bundle import CellDevices
from cell.measure.acquire import MeasurementSettings, acquire
from cell.measure.exposure import auto_exposures
from cell.pose.positioning import Station, face_spot, set_up
from cell.progress import ProgressLine
from cell.site.model import Site
from headdriver.calibration.artefact_fits import (
    INLIER_TOLERANCE_MM,
    find_plane,
    find_spheres,
    trimmed,
    trimmed_range,
)
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture
from headdriver.interfaces import SensorInfo
from headdriver.scan import Scan

logger = logging.getLogger("scancell.cell")
FRINGES_ONLY = MeasurementSettings(colour_lights=())
ARTEFACT_STANDOFF_MM = 580.0
"""The head's distance from the wall while artefacts stand in the volume in front of it (the
arm cannot fold much closer to its base)."""
FRONT_MARGIN_MM = 25.0
"""Points nearer than the wall by this much are the artefacts' (the relief stands 15 mm)."""


@dataclass(frozen=True)
class Placement:
    """An artefact in the head's frame: centre (x, y, z) mm and a rotation about z and x (deg)."""

    kind: str
    centre_mm: tuple[float, float, float]
    roll_deg: float = 0.0
    tilt_deg: float = 0.0


PLACEMENTS = (
    Placement("sphere", (0.0, 0.0, 500.0)),
    Placement("sphere", (-80.0, -50.0, 440.0)),
    Placement("sphere", (80.0, 50.0, 535.0)),
    Placement("ball-bar", (0.0, 0.0, 500.0)),
    Placement("ball-bar", (0.0, 0.0, 470.0), roll_deg=35.0, tilt_deg=15.0),
    Placement("ball-bar", (0.0, 0.0, 520.0), roll_deg=-30.0, tilt_deg=-15.0),
    Placement("plane", (0.0, 0.0, 500.0)),
    Placement("plane", (0.0, 30.0, 460.0), roll_deg=20.0, tilt_deg=15.0),
)
"""Through the volume: 440-535 mm deep, off-centre, the bar and plane turned and tilted."""


def _pose(placement: Placement) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler(
        "zx", [placement.roll_deg, placement.tilt_deg], degrees=True
    ).as_matrix()
    T[:3, 3] = placement.centre_mm
    return T


def _measure_artefact(
    devices: CellDevices, stagehand: Stagehand, placement: Placement, calibration: HeadCalibration
) -> Scan:
    """The artefact placed, measured with exposures fitted to it, and taken away again."""
    name = stagehand.place_verification_artefact(placement.kind, _pose(placement))
    try:
        regions = [
            _image_region(placement, calibration, camera.info, index)
            for index, camera in enumerate(devices.cameras)
        ]
        settings = replace(FRINGES_ONLY, exposures_ms=auto_exposures(devices, regions=regions))
        scan, _ = decode_capture(acquire(devices, settings), calibration)
    finally:
        stagehand.remove_artefact(name)
    return scan


def _outline_mm(placement: Placement) -> np.ndarray:
    """(k, 3) points around the artefact's nominal outline, head frame."""
    if placement.kind == "plane":
        spec = PlaneSpec()
        local = np.array([[x, y, 0.0] for x in (-1, 1) for y in (-1, 1)]) * [
            spec.length_mm / 2,
            spec.width_mm / 2,
            0,
        ]
    else:
        radius = (
            SphereSpec().diameter_mm if placement.kind == "sphere" else BallBarSpec().diameter_mm
        ) / 2
        centres = (
            [0.0]
            if placement.kind == "sphere"
            else [-BallBarSpec().distance_mm / 2, BallBarSpec().distance_mm / 2]
        )
        local = np.array(
            [
                [c + dx, dy, 0.0]
                for c in centres
                for dx, dy in ((-radius, 0), (radius, 0), (0, -radius), (0, radius))
            ]
        )
    T = _pose(placement)
    return local @ T[:3, :3].T + T[:3, 3]


def _image_region(
    placement: Placement, calibration: HeadCalibration, info: SensorInfo, index: int
) -> tuple[slice, slice]:
    """Where the artefact should appear in camera ``index``: its nominal outline's bounding box."""
    camera = calibration.for_sensor(index, info.width, info.height)
    T_cam_head = np.linalg.inv(calibration.T_head_cams[index])
    pixels = camera.project(_outline_mm(placement) @ T_cam_head[:3, :3].T + T_cam_head[:3, 3])
    low = np.clip(np.floor(pixels.min(axis=0)).astype(int), 0, [info.width, info.height])
    high = np.clip(np.ceil(pixels.max(axis=0)).astype(int) + 1, 0, [info.width, info.height])
    return slice(low[1], high[1]), slice(low[0], high[0])


def _front_rows(scan: Scan) -> np.ndarray:
    """Indices of the points nearer than the wall behind the artefacts (FRONT_MARGIN_MM)."""
    return np.flatnonzero(scan.points[:, 2] < ARTEFACT_STANDOFF_MM - FRONT_MARGIN_MM)


def sphere_figures(scan: Scan, calibration: HeadCalibration) -> dict[str, float]:
    spec = SphereSpec()
    fit = find_spheres(
        scan.points[_front_rows(scan)].astype(np.float64), spec.diameter_mm / 2, count=1
    )[0]
    return {
        "PF": trimmed_range(fit.residuals),
        "PS": 2 * fit.radius - spec.diameter_mm,
        "points": len(fit.points),
    }


def ball_bar_figures(scan: Scan, calibration: HeadCalibration) -> dict[str, float]:
    spec = BallBarSpec()
    a, b = find_spheres(
        scan.points[_front_rows(scan)].astype(np.float64), spec.diameter_mm / 2, count=2
    )
    return {
        "SD": float(np.linalg.norm(a.centre - b.centre)) - spec.distance_mm,
        "points": len(a.points) + len(b.points),
    }


def plane_figures(scan: Scan, calibration: HeadCalibration) -> dict[str, float]:
    """Flatness, and the plate's measured scatter over the scatter its modulation predicts."""
    front = _front_rows(scan)
    fit = find_plane(scan.points[front].astype(np.float64))
    on_plane = front[np.abs((scan.points[front] - fit.point) @ fit.normal) < INLIER_TOLERANCE_MM]
    measured = float(np.sqrt(np.mean(trimmed(fit.residuals) ** 2)))
    predicted = _predicted_normal_sigma(scan, on_plane, fit.normal, calibration)
    return {
        "F": trimmed_range(fit.residuals),
        "noise_ratio": measured / predicted,
        "points": len(fit.points),
    }


def _predicted_normal_sigma(
    scan: Scan, rows: np.ndarray, normal: np.ndarray, calibration: HeadCalibration
) -> float:
    """RMS of the predicted per-point sigma, projected from the camera ray onto the normal."""
    centres = np.stack([T[:3, 3] for T in calibration.T_head_cams])[scan.camera[rows]]
    rays = scan.points[rows] - centres
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    return float(np.sqrt(np.nanmean((scan.sigma_mm[rows] * np.abs(rays @ normal)) ** 2)))


def point_spacing_mm(scan: Scan) -> float:
    """Median distance from each point to its nearest neighbour from the same camera."""
    spacings = []
    for camera in np.unique(scan.camera):
        points = scan.points[scan.camera == camera]
        sample = points[:: max(1, len(points) // 200_000)]
        distance, _ = cKDTree(points).query(sample, k=2)
        spacings.append(np.median(distance[:, 1]))
    return float(np.mean(spacings))


FIGURES = {"sphere": sphere_figures, "ball-bar": ball_bar_figures, "plane": plane_figures}


def measure_artefacts(
    devices: CellDevices,
    stagehand: Stagehand,
    station: Station,
    calibration: HeadCalibration,
    progress: ProgressLine,
) -> list[dict]:
    """Every placement measured and evaluated; the head stands ARTEFACT_STANDOFF_MM from the
    wall."""
    width, height = station.section.size_mm
    face_spot(devices, station, width / 2, height / 2, distance_mm=ARTEFACT_STANDOFF_MM)
    results = []
    for k, placement in enumerate(PLACEMENTS):
        scan = _measure_artefact(devices, stagehand, placement, calibration)
        figures = FIGURES[placement.kind](scan, calibration)
        results.append(
            {
                "kind": placement.kind,
                "centre_mm": placement.centre_mm,
                **{k2: float(v) for k2, v in figures.items()},
            }
        )
        progress(k + 1, len(PLACEMENTS) + 1, placement.kind)
    return results


def measure_section(
    devices: CellDevices, referee: Referee, station: Station, calibration: HeadCalibration
) -> dict:
    """The demo section: relief against the truth, spacing, and HDR against single exposures on
    the glossy (lacquer, gilt) pixels."""
    width, height = station.section.size_mm
    face_spot(devices, station, width / 2, height / 2)
    scan, maps = decode_capture(acquire(devices, FRINGES_ONLY), calibration)
    glossy = [referee.glossy_pixels(c, station.section.name) for c in range(len(maps))]
    hdr = np.mean([np.isfinite(m.position)[g].mean() for m, g in zip(maps, glossy, strict=True)])
    single = np.mean(
        [
            max(((m.usable >> e) & 1)[g].mean() for e in range(len(m.usable_per_exposure)))
            for m, g in zip(maps, glossy, strict=True)
        ]
    )
    return {
        **referee.relief_report(scan, station.section.name),
        "point_spacing_mm": point_spacing_mm(scan),
        "valid_fraction_hdr": float(hdr),
        "valid_fraction_best_single": float(single),
        "points": len(scan),
    }


def run_verify(
    devices: CellDevices,
    stagehand: Stagehand,
    referee: Referee,
    site: Site,
    calibration: HeadCalibration,
    *,
    section: str,
    scale: float,
) -> dict:
    """The whole test; returns the figures (JSON-ready).

    Probing error form (PF) and size (PS) on a sphere, sphere-spacing error (SD) on a ball bar,
    flatness (F) on a plane, each in several :data:`PLACEMENTS` through the measurement volume;
    on the demo section, the relief RMS and outliers against the truth, the point spacing, the
    measured-to-predicted noise ratio and the HDR gain on glossy areas."""
    calibration.check_cameras(tuple(camera.info.serial for camera in devices.cameras))
    station = Station.first_of(site, section)
    set_up(devices, station)
    progress = ProgressLine("verify")
    artefacts = measure_artefacts(devices, stagehand, station, calibration, progress)
    relief = measure_section(devices, referee, station, calibration)
    progress(len(PLACEMENTS) + 1, len(PLACEMENTS) + 1, "demo section")

    def worst(kind: str, key: str) -> float:
        return max(abs(r[key]) for r in artefacts if r["kind"] == kind)

    return {
        "scale": scale,
        "calibration_id": calibration.id,
        "probing_form_mm": worst("sphere", "PF"),
        "probing_size_mm": worst("sphere", "PS"),
        "sphere_spacing_mm": worst("ball-bar", "SD"),
        "flatness_mm": worst("plane", "F"),
        "relief_rms_mm": relief["relief_rms_fitted_mm"],
        "outlier_fraction": relief["outlier_fraction_fitted"],
        "point_spacing_mm": relief["point_spacing_mm"],
        "noise_floor_ratio": float(
            np.mean([r["noise_ratio"] for r in artefacts if r["kind"] == "plane"])
        ),
        "valid_fraction_hdr": relief["valid_fraction_hdr"],
        "valid_fraction_best_single": relief["valid_fraction_best_single"],
        "positions": artefacts,
        "section": relief,
    }
