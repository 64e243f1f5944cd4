"""Colour calibration: the ColorChecker measured under each of the six lights by both cameras, and
one colour model per camera and light (12 pairs), chosen by leave-one-out.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace
from datetime import datetime

import numpy as np

import colour
from cell.calibrate.artefacts import PatchChartSpec, colorchecker_spec
from cell.calibrate.colour_chart import (
    MIN_CORE_PIXELS,
    ColourChartError,
    LocatedChart,
    locate_chart,
)
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.calibrate.views import head_looking_at, target_frame
from cell.devices.bundle import CellDevices
from cell.measure.acquire import MeasurementSettings, acquire
from cell.measure.lights import REFERENCE_DISTANCE_MM, lights_in_head
from cell.measure.point_colour import CameraImages, capture_colour_images
from cell.pose.chain import T_flange_head_of
from cell.pose.positioning import Station, move_head, set_up
from cell.site.model import Site
from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import RawCapture
from headdriver.colour_images import ExposureStack
from headdriver.decoding.decode import CameraMaps, decode_capture
from scancolour.calibration_file import ColourCalibration, PairCalibration
from scancolour.lighting import LightGeometry, relative_irradiance
from scancolour.models import select_colour_model
from scancolour.reflectance import ILLUMINANT, OBSERVER, reference_xyz, white_xy

logger = logging.getLogger("scancell.cell")

CHART_SETTINGS = MeasurementSettings()
"""Fringes for the chart's geometry, the ambient frame and one image per light (the site's
colour lights, :func:`colour_settings`)."""
CHART_SHAPE = colour.SpectralShape(380, 780, 5)
"""The wavelengths of the chart's reference spectra
(:class:`cell.calibrate.artefacts.PatchChartSpec`)."""
CHART_STANDOFF_MM = 100.0
"""How far in front of the wall a colour chart is put up: clear of the relief (up to the
site's ``relief_mm``) even tilted."""
MAX_SATURATED_FRACTION = 0.2
"""A patch core with more saturated pixels than this under some light is refused."""


def patch_rgb(
    located: LocatedChart,
    camera: int,
    stack: ExposureStack,
    light: LightGeometry,
    spec: PatchChartSpec,
) -> tuple[np.ndarray, float]:
    """(k, 3) each patch's median camera RGB over its core (DN at the reference exposure), each
    pixel corrected for the light it received to the light's reference (:mod:`scancolour.lighting`;
    NaN for a patch that saturated under this light at every exposure), and the light's median
    relative irradiance over the patches."""
    pixels = located.cameras[camera]
    out, irradiances = np.full((len(spec.names), 3), np.nan), []
    for index, rows in enumerate(located.patch_rows[camera]):
        if len(rows) < MIN_CORE_PIXELS:
            raise ColourChartError(
                f"patch {spec.names[index]!r}: only {len(rows)} pixels in camera {camera}; "
                "move the chart into both cameras' view"
            )
        rgb, saturated = stack.rgb_at(pixels.pixels[rows])
        irradiance = relative_irradiance(
            pixels.points[rows], np.tile(located.normal, (len(rows), 1)), light
        )
        irradiances.append(irradiance)
        if saturated.mean() <= MAX_SATURATED_FRACTION:
            out[index] = np.median(rgb[~saturated] / irradiance[~saturated, None], axis=0)
    return out, float(np.median(np.concatenate(irradiances)))


def fit_pairs(
    capture: RawCapture,
    camera_images: list[CameraImages],
    located: LocatedChart,
    lights: dict[str, LightGeometry],
    spec: PatchChartSpec,
    shape: colour.SpectralShape,
) -> tuple[PairCalibration, ...]:
    """Every camera-light pair's model from one measurement of the chart (its
    :func:`~cell.measure.point_colour.capture_colour_images`); the chart's reference spectra
    give the target XYZ under D65."""
    xyz, xy = reference_xyz(spec.spectra, shape), white_xy(shape)
    pairs = []
    for index, record in enumerate(capture.metadata["cameras"]):
        for name, stack in camera_images[index].items():
            rgb, irradiance = patch_rgb(located, index, stack, lights[name], spec)
            saturated = [spec.names[k] for k in np.flatnonzero(np.isnan(rgb[:, 0]))]
            if saturated:
                raise ColourChartError(
                    f"{record['name']} under {name}: patches {', '.join(saturated)} saturate; "
                    "lower the shortest colour exposure (MeasurementSettings.colour_exposures_ms)"
                )
            model, reports = select_colour_model(rgb, xyz, illuminant_xy=xy, observer=OBSERVER)
            pairs.append(
                PairCalibration(record["name"], name, model, reports, rgb, xyz, irradiance)
            )
            logger.info("%s under %s: %s", record["name"], name, model.form.name)
    return tuple(pairs)


def locate(
    camera_images: list[CameraImages],
    maps: list[CameraMaps],
    T_head_chart: np.ndarray,
    spec: PatchChartSpec,
) -> LocatedChart:
    """The chart's patches in each camera of a decoded measurement of it (its maps and
    :func:`~cell.measure.point_colour.capture_colour_images`), found from geometry
    (:mod:`cell.calibrate.colour_chart`)."""
    brightness = []
    for stacks in camera_images:
        first = stacks[next(iter(stacks))]
        brightness.append(lambda pixels, stack=first: stack.rgb_at(pixels).rgb[:, 1])
    located = locate_chart([(m.points, m.valid) for m in maps], brightness, T_head_chart, spec)
    logger.info("colour chart found %.1f, %.1f mm from its nominal place", *located.shift_mm)
    return located


def colour_settings(site: Site) -> MeasurementSettings:
    """What a colour calibration or check measures with: the design's exposures, the site's colour
    lights."""
    return replace(CHART_SETTINGS, colour_lights=site.lights.colour)


def calibrate_colour_job(
    devices: CellDevices,
    site: Site,
    head_calibration: HeadCalibration,
    *,
    section: str,
    place_chart: Callable[[np.ndarray], None] | None = None,
    spec: PatchChartSpec | None = None,
    hand_eye: HandEyeCalibration | None = None,
) -> ColourCalibration:
    """Measure the chart in front of ``section`` and fit the 12 models.

    The head first moves to face the spot in front of the section; then ``place_chart``
    (T_head_chart) has the chart put up centred in front of it at the working distance
    (the virtual cell places it; on hardware the operator mounts it by the laser pointers).
    ``hand_eye``: the head's pose on the flange, which places the column lights in the head
    frame (None: the nominal design).
    """
    spec = spec or colorchecker_spec()
    station = Station.first_of(site, section)
    set_up(devices, station)
    T_room_chart = target_frame(station, spec.size_mm, standoff_mm=CHART_STANDOFF_MM)
    T_room_head = head_looking_at(
        T_room_chart,
        np.array([spec.size_mm[0] / 2, spec.size_mm[1] / 2, 0.0]),
        (0.0, 0.0, 0.0, 1.0),
    )
    move_head(
        devices,
        station,
        T_room_head,
        label="colour chart",
        T_flange_head=T_flange_head_of(hand_eye),
    )
    T_head_chart = np.linalg.inv(T_room_head) @ T_room_chart
    if place_chart is not None:
        place_chart(T_head_chart)
    capture = acquire(devices, colour_settings(site))
    _, maps = decode_capture(capture, head_calibration)
    images = capture_colour_images(capture)
    located = locate(images, maps, T_head_chart, spec)
    lights = lights_in_head(devices.arm.reported_pose(), T_flange_head_of(hand_eye))
    pairs = fit_pairs(capture, images, located, lights, spec, CHART_SHAPE)
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return ColourCalibration(
        f"colour-{stamp}",
        head_calibration.id,
        spec.name,
        ILLUMINANT,
        OBSERVER,
        REFERENCE_DISTANCE_MM,
        pairs,
    )


def pair_summary(calibration: ColourCalibration) -> list[dict]:
    """Per camera-light pair: the selected form, training and leave-one-out dE2000."""
    out = []
    for pair in calibration.pairs:
        report = pair.selected
        out.append(
            {
                "camera": pair.camera,
                "light": pair.light,
                "form": pair.model.form.name,
                "train_mean_de2000": round(report.train_mean_de2000, 3),
                "train_max_de2000": round(report.train_max_de2000, 3),
                "loo_mean_de2000": round(report.loo_mean_de2000, 3),
                "loo_max_de2000": round(report.loo_max_de2000, 3),
            }
        )
    return out
