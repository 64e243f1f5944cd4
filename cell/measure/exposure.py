"""Choosing the HDR exposures for what stands in front of the head (auto-exposure): the shortest
keeps the object's brightest pixels just below saturation.
"""

from __future__ import annotations

import logging

import numpy as np

from cell.devices.bundle import CellDevices
from headdriver.interfaces import SensorInfo
from headdriver.patterns import PatternFrame

logger = logging.getLogger("scancell.cell")

PROBE_MS = 20.0
"""Exposure of the probe image under full white (short enough not to saturate on white)."""
BRIGHT_PERCENTILE = 99.0
"""The brightest this share of pixels (per camera) sets the shortest exposure."""
TARGET_FRACTION = 0.9
"""Of the sensor's full scale, for that percentile under full white."""
EXPOSURE_LIMITS_MS = (1.0, 2000.0)


Region = tuple[slice, slice]
"""Rows, columns of one camera's image."""


def auto_exposures(
    devices: CellDevices,
    ladder: tuple[float, ...] = (1.0, 2.0, 4.0),
    regions: list[Region] | None = None,
) -> tuple[float, ...]:
    """Exposures (ms) ``shortest * ladder``: ``shortest`` brings the BRIGHT_PERCENTILE of the
    full-white image of the brighter camera (within each camera's ``regions`` entry, if
    given: where the object is) to TARGET_FRACTION of full scale. The projector is off
    again afterwards, whatever happens.

    The design's exposures (:class:`cell.measure.acquire.MeasurementSettings`) span the dark and
    glossy decoration of a room; a bright, uniform object such as a white calibration artefact
    is better served by a ladder fitted to it, so that the fringe modulation, and with it the
    phase accuracy, is as high as the sensor allows."""
    width, height = devices.projector.resolution
    try:
        devices.lights.all_off()
        devices.projector.load_sequence([PatternFrame("white").render(width, height)])
        devices.projector.show(0)
        images = [camera.capture(PROBE_MS) for camera in devices.cameras]
        if regions is not None:
            images = [image[region] for image, region in zip(images, regions, strict=True)]
        scale = min(
            _exposure_scale(image, camera.info)
            for image, camera in zip(images, devices.cameras, strict=True)
        )
    finally:
        devices.projector.off()
    shortest = float(np.clip(PROBE_MS * scale, *EXPOSURE_LIMITS_MS))
    exposures = tuple(round(float(np.clip(shortest * k, *EXPOSURE_LIMITS_MS)), 1) for k in ladder)
    logger.info("auto-exposure: %s ms", exposures)
    return exposures


def _exposure_scale(image: np.ndarray, info: SensorInfo) -> float:
    """Factor on the probe exposure that brings the bright percentile to the target."""
    full_scale = (1 << info.bit_depth) - 1 - info.black_level_dn
    if image.size == 0:
        raise ValueError("auto-exposure region is empty: the object is outside the camera's view")
    bright = float(np.percentile(image, BRIGHT_PERCENTILE)) - info.black_level_dn
    if bright >= 0.98 * full_scale:
        return 0.5  # saturated even at the probe: halve and let HDR sort it out
    return TARGET_FRACTION * full_scale / max(bright, 1.0)
