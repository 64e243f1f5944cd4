"""Per-point colour of a decoded measurement: every point gets XYZ and CIELab from the six
lights' images of the camera that measured it (see :mod:`scancolour.per_point`)."""

from __future__ import annotations

import numpy as np

from headdriver.capture_io import RawCapture
from headdriver.colour_images import ColourImage, demosaiced, rgb_at
from headdriver.decode import _camera_info
from headdriver.scan import Scan
from scancolour.calibration_file import ColourCalibration
from headdriver.calibration import HeadCalibration
from scancolour.lighting import LightGeometry, mirror_angle_deg, relative_irradiance
from scancolour.per_point import ColourSettings, PointColour, point_colour


class ColourCaptureError(ValueError):
    """A capture lacks what colour needs (its ambient frame, a light's image)."""


def colour_images(capture: RawCapture, camera: str) -> tuple[dict[str, ColourImage], ColourImage]:
    """Each light's demosaiced image of ``camera`` and its ambient frame."""
    info = _camera_info(capture, camera)
    ambient = capture.select(camera=camera, kind="ambient")
    if not ambient:
        raise ColourCaptureError(f"capture has no ambient frame for {camera}: colour needs it (measure again with this version)")
    images = {r.light: demosaiced(capture.image(r.file), info) for r in capture.select(camera=camera, kind="colour")}
    return images, demosaiced(capture.image(ambient[0].file), info)


CameraImages = tuple[dict[str, ColourImage], ColourImage]
"""One camera's colour images by light, and its ambient frame."""


def capture_colour_images(capture: RawCapture) -> list[CameraImages]:
    """:func:`colour_images` of every camera of ``capture``, in its camera order (demosaic
    once, use for locating a chart, fitting and colouring alike)."""
    return [colour_images(capture, record["name"]) for record in capture.metadata["cameras"]]


def _normals_or_towards_head(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Normals (n, 3), with the direction to the head's origin where a normal is unknown
    (at the edge of the measured area)."""
    missing = ~np.isfinite(normals).all(axis=1)
    out = normals.astype(np.float64, copy=True)
    out[missing] = -points[missing] / np.linalg.norm(points[missing], axis=1, keepdims=True)
    return out


CHUNK_POINTS = 1_000_000
"""Points coloured at a time (about 0.5 GB of working arrays for six lights)."""


def _chunk_colour(rows: np.ndarray, scan: Scan, centre: np.ndarray, pairs: list, images: dict[str, ColourImage],  # type: ignore[type-arg]
                  ambient: ColourImage, lights: dict[str, LightGeometry], settings: ColourSettings,
                  keep_signals: bool) -> PointColour:
    points = scan.points[rows].astype(np.float64)
    normals = _normals_or_towards_head(points, scan.normals[rows])
    rgb, saturated = np.empty((len(rows), len(pairs), 3)), np.empty((len(rows), len(pairs)), dtype=bool)
    irradiance, mirror = np.empty((len(rows), len(pairs))), np.empty((len(rows), len(pairs)))
    for j, pair in enumerate(pairs):
        rgb[:, j], saturated[:, j] = rgb_at(images[pair.light], ambient, scan.pixel[rows])
        irradiance[:, j] = relative_irradiance(points, normals, lights[pair.light])
        mirror[:, j] = mirror_angle_deg(points, normals, centre, lights[pair.light])
    return point_colour(rgb, saturated, irradiance, mirror, [p.chart_irradiance for p in pairs], [p.model for p in pairs],
                        illuminant_xy=pairs[0].model.illuminant_xy, settings=settings, keep_signals=keep_signals)


def camera_colour(name: str, camera_images: CameraImages, scan: Scan, camera: int, calibration: ColourCalibration,
                  head: HeadCalibration, lights: dict[str, LightGeometry], settings: ColourSettings,
                  keep_signals: bool = False) -> tuple[np.ndarray, PointColour]:
    """The rows of ``scan`` measured by camera index ``camera`` (called ``name``, with its
    ``camera_images``) and their colour."""
    rows = np.flatnonzero(scan.camera == camera)
    pairs = [p for p in calibration.pairs if p.camera == name]
    images, ambient = camera_images
    missing = [p.light for p in pairs if p.light not in images]
    if missing:
        raise ColourCaptureError(f"capture has no {name} image under {', '.join(missing)}; colour needs all calibrated lights")
    centre = head.T_head_cams[camera][:3, 3]
    chunks = [_chunk_colour(rows[k:k + CHUNK_POINTS], scan, centre, pairs, images, ambient, lights, settings, keep_signals)
              for k in range(0, max(len(rows), 1), CHUNK_POINTS)]
    signals = np.concatenate([c.image_signal for c in chunks]) if keep_signals else None
    return rows, PointColour(*(np.concatenate([getattr(c, f) for c in chunks]) for f in ("xyz", "lab", "images")), signals)


def scan_colour(capture: RawCapture, scan: Scan, calibration: ColourCalibration, head: HeadCalibration,
                lights: dict[str, LightGeometry], settings: ColourSettings = ColourSettings(),
                keep_signals: bool = False, images: list[CameraImages] | None = None) -> PointColour:
    """XYZ and CIELab (D65, 2 deg) of every point of ``scan``, decoded from ``capture``
    (and each image's corrected signal with ``keep_signals``, in the calibration's light order).
    ``images``: the capture's :func:`capture_colour_images`, if already made."""
    images = capture_colour_images(capture) if images is None else images
    xyz, lab = np.full((len(scan), 3), np.nan), np.full((len(scan), 3), np.nan)
    used = np.zeros(len(scan), dtype=np.uint8)
    per_image = None
    for camera, record in enumerate(capture.metadata["cameras"]):
        rows, colour = camera_colour(record["name"], images[camera], scan, camera, calibration, head, lights, settings, keep_signals)
        xyz[rows], lab[rows], used[rows] = colour.xyz, colour.lab, colour.images
        if keep_signals:
            per_image = np.full((len(scan),) + colour.image_signal.shape[1:], np.nan, np.float32) if per_image is None else per_image
            per_image[rows] = colour.image_signal
    return PointColour(xyz, lab, used, per_image)
