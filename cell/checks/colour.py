"""`cell colour-check`: the colour pipeline against colours it was not fitted on, each patch scored
against its reference and against the floor of what the camera can reach at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

import colour
from cell.backends import Referee, Stagehand
from cell.calibrate.artefacts import PatchChartSpec, cie2017_sample_specs
from cell.calibrate.colour import CHART_SHAPE, CHART_STANDOFF_MM, colour_settings, locate, patch_rgb
from cell.calibrate.colour_chart import LocatedChart
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.calibrate.views import head_looking_at, target_frame
from cell.checks.colour_section import (
    OVERLAP_SPOTS_MM,
    consistency_de2000,
    finish_figures,
    measure_section_colour,
    specular_de2000,
)
from cell.devices.bundle import CellDevices
from cell.measure.acquire import acquire
from cell.measure.lights import lights_in_head
from cell.measure.point_colour import CameraImages, capture_colour_images, scan_colour
from cell.pose.chain import T_flange_head_of
from cell.pose.positioning import Station, move_head, set_up
from cell.progress import ProgressLine
from cell.site.model import Site
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture
from headdriver.head_design import NOMINAL_HEAD
from headdriver.scan import Scan
from scancolour.calibration_file import ColourCalibration
from scancolour.combine import combine_lab
from scancolour.model_forms import ModelForm
from scancolour.models import fit_colour_model
from scancolour.reflectance import reference_xyz, white_xy

HELD_OUT_TILTS_DEG = ((12.0, 0.0), (0.0, -15.0))
"""Each held-out chart's tilt about its x and y axes, degrees."""


@dataclass(frozen=True)
class ChartResult:
    """Per patch (k,): measured and reference CIELab (k, 3), dE2000, and the floor's dE2000."""

    measured_lab: np.ndarray
    reference_lab: np.ndarray
    de2000: np.ndarray
    floor_de2000: np.ndarray


def _tilted_chart(spec: PatchChartSpec, tilt_deg: tuple[float, float]) -> np.ndarray:
    """``T_head_chart``: the chart centred on the head's axis at the working distance."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xy", tilt_deg, degrees=True).as_matrix()
    centre = np.array([spec.size_mm[0] / 2, spec.size_mm[1] / 2, 0.0])
    T[:3, 3] = np.array([0.0, 0.0, NOMINAL_HEAD.working_distance_mm]) - T[:3, :3] @ centre
    return T


def _scan_rows(scan: Scan, camera: int, pixels: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The scan rows of camera ``camera``'s ``pixels`` (n, 2)."""
    lookup = np.full(shape, -1, dtype=np.int64)
    rows = np.flatnonzero(scan.camera == camera)
    lookup[scan.pixel[rows, 1], scan.pixel[rows, 0]] = rows
    return lookup[pixels[:, 1], pixels[:, 0]]


def patch_labs(
    scan: Scan, lab: np.ndarray, located: LocatedChart, shapes: list[tuple[int, int]]
) -> np.ndarray:
    """(k, 3) each patch's median CIELab over its core's points in every camera."""
    out = np.empty((len(located.patch_rows[0]), 3))
    for index in range(len(out)):
        rows = np.concatenate(
            [
                _scan_rows(
                    scan, c, located.cameras[c].pixels[located.patch_rows[c][index]], shapes[c]
                )
                for c in range(len(located.cameras))
            ]
        )
        out[index] = np.nanmedian(lab[rows], axis=0)
    return out


def floor_labs(
    camera_images: list[CameraImages],
    located: LocatedChart,
    lights: dict,
    xyz: np.ndarray,
    spec: PatchChartSpec,
    xy: np.ndarray,
) -> list[np.ndarray]:
    """Per camera (k, 3): the lights combined, each light's colour from the best 3x3 fitted
    on these patches themselves."""
    out = []
    for camera, stacks in enumerate(camera_images):
        labs = []
        for name, stack in stacks.items():
            rgb, _ = patch_rgb(located, camera, stack, lights[name], spec)
            lab = np.full(rgb.shape, np.nan)
            unsaturated = np.isfinite(rgb[:, 0])
            model = fit_colour_model(
                rgb[unsaturated], xyz[unsaturated], ModelForm("linear", 1), illuminant_xy=xy
            )
            lab[unsaturated] = colour.XYZ_to_Lab(model.apply(rgb[unsaturated]), xy)
            labs.append(lab)
        stacked = np.stack(labs, axis=1)
        out.append(combine_lab(stacked, np.isfinite(stacked[..., 0])).lab)
    return out


def measure_held_out(
    devices: CellDevices,
    stagehand: Stagehand,
    station: Station,
    head: HeadCalibration,
    calibration: ColourCalibration,
    spec: PatchChartSpec,
    tilt_deg: tuple[float, float],
    hand_eye: HandEyeCalibration | None = None,
) -> ChartResult:
    """Put one held-out chart up in front of the head, measure it and score its patches.

    The chart is tilted by ``tilt_deg`` (so the lights' geometry correction matters) and measured
    through the whole pipeline: fringes, decoding, each light's image, the models, the
    combination. Each patch's CIELab is compared with the sample's reference (D65, 2 deg), and
    so is the floor (:func:`floor_labs`): what the camera can reach at all."""
    T_room_target = target_frame(station, spec.size_mm, standoff_mm=CHART_STANDOFF_MM)
    centre = np.array([spec.size_mm[0] / 2, spec.size_mm[1] / 2, 0.0])
    move_head(
        devices,
        station,
        head_looking_at(T_room_target, centre, (0.0, 0.0, 0.0, 1.0)),
        label=spec.name,
        T_flange_head=T_flange_head_of(hand_eye),
    )
    T_head_chart = _tilted_chart(spec, tilt_deg)
    stagehand.place_colour_chart(T_head_chart, spec)
    try:
        capture = acquire(devices, colour_settings(station.site))
    finally:
        stagehand.remove_artefact(spec.name)
    scan, maps = decode_capture(capture, head)
    images = capture_colour_images(capture)
    located = locate(images, maps, T_head_chart, spec)
    lights = lights_in_head(devices.arm.reported_pose(), T_flange_head_of(hand_eye))
    lab = scan_colour(capture, scan, calibration, head, lights, images=images).lab
    xyz, xy = reference_xyz(spec.spectra, CHART_SHAPE), white_xy(CHART_SHAPE)
    reference = colour.XYZ_to_Lab(xyz, xy)
    measured = patch_labs(scan, lab, located, [m.valid.shape for m in maps])
    floor = np.mean(
        [
            colour.delta_E(f, reference, method="CIE 2000")
            for f in floor_labs(images, located, lights, xyz, spec, xy)
        ],
        axis=0,
    )
    return ChartResult(
        measured, reference, colour.delta_E(measured, reference, method="CIE 2000"), floor
    )


def run_colour_check(
    devices: CellDevices,
    stagehand: Stagehand,
    referee: Referee,
    site: Site,
    head: HeadCalibration,
    calibration: ColourCalibration,
    *,
    section: str,
    hand_eye: HandEyeCalibration | None = None,
) -> dict:
    """The figures of `cell colour-check` (one JSON object): the 99 CIE 2017 colour-fidelity
    samples as two held-out charts, then the section at :data:`OVERLAP_SPOTS_MM`. ``hand_eye``
    aims the head and places the lights (None: the nominal design)."""
    station = Station.first_of(site, section)
    set_up(devices, station)
    progress, total = ProgressLine("colour check"), len(HELD_OUT_TILTS_DEG) + len(OVERLAP_SPOTS_MM)
    charts = []
    for spec, tilt in zip(cie2017_sample_specs(), HELD_OUT_TILTS_DEG, strict=True):
        charts.append(
            measure_held_out(devices, stagehand, station, head, calibration, spec, tilt, hand_eye)
        )
        progress(len(charts), total, spec.name)
    de = np.concatenate([c.de2000 for c in charts])
    floor = np.concatenate([c.floor_de2000 for c in charts])
    sections = []
    for spot in OVERLAP_SPOTS_MM:
        sections.append(
            measure_section_colour(devices, referee, station, head, calibration, spot, hand_eye)
        )
        progress(len(charts) + len(sections), total, f"{station.section.name} at {spot}")
    specular, highlighted_points = specular_de2000(sections[0])
    consistency, same_points = consistency_de2000(sections[0], sections[1])
    by_finish = finish_figures(sections)
    selected = [p.selected for p in calibration.pairs]
    return {
        "colour_calibration_id": calibration.id,
        "train_mean_de2000": float(np.mean([r.train_mean_de2000 for r in selected])),
        "train_max_de2000": float(np.max([r.train_max_de2000 for r in selected])),
        "heldout_mean_de2000": float(de.mean()),
        "heldout_max_de2000": float(de.max()),
        "floor_mean_de2000": float(floor.mean()),
        "specular_mean_de2000": specular,
        "consistency_median_de2000": consistency,
        "highlighted_points": highlighted_points,
        "same_points": same_points,
        **by_finish,
    }
