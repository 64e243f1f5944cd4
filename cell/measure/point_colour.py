"""Per-point colour of a decoded measurement: every point gets XYZ and CIELab from the six lights'
images of the camera that measured it (see :mod:`scancolour.point_colour_reference`; computed by
the compiled :func:`scancolour.point_colour.colour_points`)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import FrameRecord, RawCapture
from headdriver.colour_images import CHROMA_WINDOW_CELLS, ExposureStack, exposure_stack
from headdriver.decoding.decode import _camera_info
from headdriver.scan import Scan
from scancolour.calibration_file import ColourCalibration
from scancolour.lighting import LightGeometry
from scancolour.point_colour import ColourSettings, PointColour, colour_points


class ColourCaptureError(ValueError):
    """A capture lacks what colour needs (its ambient frame, a light's image)."""


CameraImages = dict[str, ExposureStack]
"""One camera's colour frames: each light's exposure stack, each exposure less its ambient frame."""


def colour_images(
    capture: RawCapture, camera: str, chroma_window_cells: int = CHROMA_WINDOW_CELLS
) -> CameraImages:
    """Each light's exposure stack of ``camera``: its raw frames at every colour exposure, each
    less the ambient frame of that exposure, with chroma over ``chroma_window_cells`` (the
    frames are read in threads; PNG decoding releases the interpreter)."""
    info = _camera_info(capture, camera)
    ambients = {r.exposure_ms: r for r in capture.select(camera=camera, kind="ambient")}
    if not ambients:
        raise ColourCaptureError(
            f"capture has no ambient frame for {camera}: colour needs it (measure again with this "
            f"version)"
        )
    exposures = sorted(ambients)
    by_light: dict[str, dict[float, FrameRecord]] = {}
    for record in capture.select(camera=camera, kind="colour"):
        by_light.setdefault(str(record.light), {})[record.exposure_ms] = record
    for light, records in by_light.items():
        if sorted(records) != exposures:
            raise ColourCaptureError(
                f"{camera} under {light} has colour exposures {sorted(records)} ms but ambient "
                f"frames at "
                f"{exposures} ms; the capture is incomplete (measure again)"
            )
    files = [ambients[e].file for e in exposures] + [
        records[e].file for records in by_light.values() for e in exposures
    ]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        raw = dict(zip(files, pool.map(capture.image, files), strict=True))
    dark = [raw[ambients[e].file] for e in exposures]
    return {
        light: exposure_stack(
            [raw[records[e].file] for e in exposures], dark, info, exposures, chroma_window_cells
        )
        for light, records in by_light.items()
    }


def capture_colour_images(
    capture: RawCapture, chroma_window_cells: int = CHROMA_WINDOW_CELLS
) -> list[CameraImages]:
    """:func:`colour_images` of every camera of ``capture``, in its camera order (made once,
    used for locating a chart, fitting and colouring alike)."""
    return [
        colour_images(capture, record["name"], chroma_window_cells)
        for record in capture.metadata["cameras"]
    ]


def _camera_rows(scan: Scan, camera: int) -> tuple[np.ndarray, slice | None]:
    """The rows of ``scan`` measured by camera index ``camera``, and the same as a slice
    where they are one run (as decoding writes them), else None."""
    rows = np.flatnonzero(scan.camera == camera)
    run = (
        slice(int(rows[0]), int(rows[-1]) + 1)
        if len(rows) and rows[-1] - rows[0] + 1 == len(rows)
        else None
    )
    return rows, run


def _colour_rows(
    name: str,
    camera_images: CameraImages,
    scan: Scan,
    rows: np.ndarray | slice,
    camera: int,
    calibration: ColourCalibration,
    head: HeadCalibration,
    lights: dict[str, LightGeometry],
    settings: ColourSettings,
    keep_signals: bool,
    out: PointColour | None = None,
) -> PointColour:
    """Colour of the ``rows`` of ``scan`` (all measured by camera ``camera``, called ``name``),
    written into ``out`` where given; ``camera_images``: its lights' exposure stacks."""
    pairs = [p for p in calibration.pairs if p.camera == name]
    missing = [p.light for p in pairs if p.light not in camera_images]
    if missing:
        raise ColourCaptureError(
            f"capture has no {name} image under {', '.join(missing)}; colour needs all calibrated "
            f"lights"
        )
    return colour_points(
        scan.points[rows],
        scan.normals[rows],
        scan.pixel[rows],
        [camera_images[p.light] for p in pairs],
        [lights[p.light] for p in pairs],
        head.T_head_cams[camera][:3, 3],
        [p.chart_irradiance for p in pairs],
        [p.model for p in pairs],
        illuminant_xy=pairs[0].model.illuminant_xy,
        settings=settings,
        keep_signals=keep_signals,
        out=out,
    )


def camera_colour(
    name: str,
    camera_images: CameraImages,
    scan: Scan,
    camera: int,
    calibration: ColourCalibration,
    head: HeadCalibration,
    lights: dict[str, LightGeometry],
    settings: ColourSettings,
    keep_signals: bool = False,
) -> tuple[np.ndarray, PointColour]:
    """The rows of ``scan`` measured by camera index ``camera`` (called ``name``, with its
    ``camera_images``) and their colour."""
    rows, run = _camera_rows(scan, camera)
    return rows, _colour_rows(
        name,
        camera_images,
        scan,
        rows if run is None else run,
        camera,
        calibration,
        head,
        lights,
        settings,
        keep_signals,
    )


def scan_colour(
    capture: RawCapture,
    scan: Scan,
    calibration: ColourCalibration,
    head: HeadCalibration,
    lights: dict[str, LightGeometry],
    settings: ColourSettings = ColourSettings(),
    keep_signals: bool = False,
    images: list[CameraImages] | None = None,
) -> PointColour:
    """XYZ and CIELab (D65, 2 deg; float32) of every point of ``scan``, decoded from ``capture``
    (and each image's corrected signal with ``keep_signals``, in the calibration's light order).
    ``images``: the capture's :func:`capture_colour_images`, if already made (else each
    camera's are made just before its points are coloured and dropped after: half the
    memory). Each camera's run of rows is coloured in place in the result (compiled, in
    parallel over the points)."""
    cameras = [record["name"] for record in capture.metadata["cameras"]]
    lights_per_camera = max(
        (sum(p.camera == name for p in calibration.pairs) for name in cameras), default=0
    )
    out = PointColour(
        np.empty((len(scan), 3), np.float32),
        np.empty((len(scan), 3), np.float32),
        np.zeros(len(scan), dtype=np.uint8),
        np.empty((len(scan), lights_per_camera), np.float32) if keep_signals else None,
    )
    coloured = np.zeros(len(scan), dtype=bool)
    for camera, name in enumerate(cameras):
        rows, run = _camera_rows(scan, camera)
        camera_images = (
            images[camera]
            if images is not None
            else (colour_images(capture, name) if len(rows) else {})
        )
        if run is not None:
            view = PointColour(
                out.xyz[run],
                out.lab[run],
                out.images[run],
                None if out.image_signal is None else out.image_signal[run],
            )
            _colour_rows(
                name,
                camera_images,
                scan,
                run,
                camera,
                calibration,
                head,
                lights,
                settings,
                keep_signals,
                out=view,
            )
        elif len(rows):
            colour = _colour_rows(
                name,
                camera_images,
                scan,
                rows,
                camera,
                calibration,
                head,
                lights,
                settings,
                keep_signals,
            )
            for field in ("xyz", "lab", "images", "image_signal"):
                if getattr(out, field) is not None:
                    getattr(out, field)[rows] = getattr(colour, field)
        coloured[rows] = True
        del camera_images
    if not coloured.all():  # rows of no camera of the capture
        out.xyz[~coloured], out.lab[~coloured] = np.nan, np.nan
        if out.image_signal is not None:
            out.image_signal[~coloured] = np.nan
    return out
