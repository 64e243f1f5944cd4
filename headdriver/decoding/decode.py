"""Decoding a raw capture into a scan (:func:`decode_capture`): per exposure phase and Gray
code, HDR choice, phase discontinuity filter, triangulation of each camera with the projector
and then, where the other camera sees the same spot, camera to camera through equal phase;
normals, quality."""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import numpy as np

from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import RawCapture
from headdriver.decoding.decode_kernels import decode_hdr, discontinuity_filter
from headdriver.decoding.point_lists import compact_pixels, first_rows
from headdriver.decoding.stereo import stereo_triangulate
from headdriver.decoding.triangulation import triangulate
from headdriver.interfaces import SensorInfo
from headdriver.patterns import sequence_from_list
from headdriver.scan import Scan
from headdriver.sequence_layout import SequenceLayout, layout_of

logger = logging.getLogger("scancell.headdriver")


@dataclass(frozen=True)
class DecodeSettings:
    """Thresholds of decoding (documented defaults).

    ``min_modulation_to_noise``: a pixel is decoded only where the fringe modulation B is
    this many times the intensity noise sigma_I (from the camera's photon-transfer data);
    at 5 the phase noise is 0.12 rad for 6 steps, and noise alone almost never passes
    (P(B/sigma_I > 5) = exp(-5^2 N / 4) for pure noise). ``filter_threshold_rad`` and
    ``filter_max_differing``: a pixel is masked when it differs by more than that phase
    from what more than that many of its 4 opposite-neighbour pairs predict (1 rad = 2.5
    projector px at the 16 px period).
    ``edge_margin_px``: projector columns this close to its image's edges are not used (the
    defocused fringes are cut off there, biasing the phase by up to half a pixel).
    ``triangulation``: ``"stereo"`` (camera to camera through equal phase where both
    cameras see a spot, the camera-projector point elsewhere) or ``"projector"`` (each
    camera with the projector only). ``stereo_max_shift_mm``: a stereo depth this far along
    the ray from the camera-projector point is a false match and the pixel is dropped.
    ``max_sigma_mm``: points whose predicted depth uncertainty (1 sigma) exceeds this are
    dropped (grazing views, very dark or barely lit spots); it is the head's accuracy
    specification.
    ``max_sigma_projector_mm``: the stricter limit for camera-projector points when stereo
    is on (docs/decisions/0007). Those are spots only one camera sees from this pose (steep
    relief, rims): a loss that depends on the view, so overlapping measurements see them from
    elsewhere, while a dark pigment is dark from every pose. Their rim points widen the
    probing form on a sphere; the limit was set by it (``cell verify`` measures it).
    ``normal_baseline_mm``: a point's normal is taken across about this much of the surface
    (grid neighbours up to 8 pixels either side). From direct neighbours at full resolution
    the point noise tilts normals by more than lacquer's highlight lobe, which the colour's
    specular cone is computed from; across this baseline the tilt is far smaller, while
    relief of a millimetre and more keeps its shape (docs/decisions/0011).
    """

    min_modulation_to_noise: float = 5.0
    edge_margin_px: float = 4.0
    filter_threshold_rad: float = 1.0
    filter_max_differing: int = 1
    triangulation: str = "stereo"
    stereo_max_shift_mm: float = 1.0
    max_sigma_mm: float = 0.05
    max_sigma_projector_mm: float = 0.02
    normal_baseline_mm: float = 0.8

    def __post_init__(self) -> None:
        if self.triangulation not in ("stereo", "projector"):
            raise ValueError(
                f"triangulation must be 'stereo' or 'projector', not {self.triangulation!r}"
            )


@dataclass
class CameraMaps:
    """Per-pixel results (h, w) for one camera: projector column (px, NaN: none), chosen
    modulation and mean (DN), chosen exposure index (-1: none), how many pixels each exposure
    alone would pass (unsaturated, above the noise test) and per pixel a bit per exposure that
    does (``usable``), the filtered mask, points (h, w, 3) head frame, predicted sigma (mm),
    the sigma of the projector column (px) and whether the point came from the two cameras
    (``stereo``)."""

    position: np.ndarray
    modulation: np.ndarray
    mean: np.ndarray
    exposure: np.ndarray
    usable_per_exposure: np.ndarray
    usable: np.ndarray
    valid: np.ndarray
    points: np.ndarray
    sigma_mm: np.ndarray
    sigma_px: np.ndarray
    stereo: np.ndarray


FALLBACK_NOISE_FRACTION = 0.002
"""Without the camera's EMVA data the intensity noise is taken as this fraction of full scale
(so B must reach 1 % of full scale at the default ratio of 5)."""
CAMERA_DEFAULTS = {
    "bayer_pattern": "none",
    "black_level_dn": 0.0,
    "pixel_pitch_um": 0.0,
    "model": "unknown",
    "serial": "unknown",
}


def _camera_info(capture: RawCapture, name: str) -> SensorInfo:
    """The camera's record, completed for captures from elsewhere (no EMVA data: a fixed
    noise floor; see FALLBACK_NOISE_FRACTION)."""
    record = {
        **CAMERA_DEFAULTS,
        **next(c for c in capture.metadata["cameras"] if c["name"] == name),
    }
    if "electrons_per_dn" not in record or "read_noise_e" not in record:
        record["electrons_per_dn"] = 1e9  # no shot-noise term
        record["read_noise_e"] = (
            1e9 * FALLBACK_NOISE_FRACTION * ((1 << int(record["bit_depth"])) - 1)
        )
    return SensorInfo(**{k: record[k] for k in SensorInfo.__dataclass_fields__})


BAND_ROWS = 64
"""Rows decoded at a time: the band's 48 frames (20 MB at full width) are copied into one
reused buffer, which stays in cache while the compiled kernel reads each pixel's frames."""


def frame_images(capture: RawCapture, camera: str, frame_count: int) -> list[list[np.ndarray]]:
    """[exposure][pattern index] raw (h, w) images of one camera, as stored (8 or 16 bit)."""
    images = []
    for exposure_ms in capture.metadata["exposures_ms"]:
        records = {
            r.pattern_index: r
            for r in capture.select(camera=camera, kind="fringe", exposure_ms=exposure_ms)
        }
        missing = sorted(set(range(frame_count)) - set(records))
        if missing:
            raise ValueError(
                f"capture has no {camera} frames {missing} at {exposure_ms} ms: it is incomplete"
            )
        images.append([capture.image(records[index].file) for index in range(frame_count)])
    return images


def load_stack(capture: RawCapture, camera: str, frame_count: int) -> np.ndarray:
    """(exposures, frames, h, w) uint16 raw images of one camera, by pattern index."""
    return np.array(frame_images(capture, camera, frame_count), dtype=np.uint16)


@dataclass(frozen=True)
class PixelDecode:
    """Per pixel (h, w) of one camera, HDR chosen: projector column (px, NaN: none), its
    predicted sigma (px), modulation B and mean A (DN above black), the chosen exposure
    (-1: none) and a bit per exposure that passed alone (see :func:`decode_hdr`)."""

    position: np.ndarray
    sigma_px: np.ndarray
    modulation: np.ndarray
    mean: np.ndarray
    exposure: np.ndarray
    usable: np.ndarray


def decode_pixels(
    images: np.ndarray | list[list[np.ndarray]],
    layout: SequenceLayout,
    info: SensorInfo,
    settings: DecodeSettings,
    projector_width: int,
) -> PixelDecode:
    """Decode one camera's ``images`` ((exposures, frames, h, w) array, or [exposure][frame]
    (h, w) images) band by band of BAND_ROWS rows. The images are not modified."""
    exposures, frames = len(images), len(images[0])
    h, w = images[0][0].shape
    out = PixelDecode(
        np.empty((h, w), np.float32),
        np.empty((h, w), np.float32),
        np.empty((h, w), np.float32),
        np.empty((h, w), np.float32),
        np.empty((h, w), np.int8),
        np.empty((h, w), np.uint8),
    )
    band = np.empty((exposures, frames, min(BAND_ROWS, h), w), dtype=np.uint16)
    cos_shift, sin_shift = np.cos(layout.shifts), np.sin(layout.shifts)
    for y0 in range(0, h, BAND_ROWS):
        rows = min(BAND_ROWS, h - y0)
        for e in range(exposures):
            for f in range(frames):
                band[e, f, :rows] = images[e][f][y0 : y0 + rows]
        rows_out = [
            a[y0 : y0 + rows]
            for a in (
                out.position,
                out.modulation,
                out.mean,
                out.exposure,
                out.usable,
                out.sigma_px,
            )
        ]
        decode_hdr(
            band[:, :, :rows],
            layout.phase,
            cos_shift,
            sin_shift,
            layout.gray,
            layout.gray_inverse,
            layout.complement,
            layout.complement_inverse,
            layout.white,
            layout.black,
            float(layout.period_px),
            float(projector_width),
            settings.edge_margin_px,
            float(info.black_level_dn),
            (1 << info.bit_depth) - 1,
            1.0 / info.electrons_per_dn,
            info.read_noise_e / info.electrons_per_dn,
            settings.min_modulation_to_noise,
            *rows_out,
        )
    return out


def decode_camera(
    capture: RawCapture, index: int, calibration: HeadCalibration, settings: DecodeSettings
) -> CameraMaps:
    """Everything per pixel for camera ``index`` of the capture."""
    name = capture.metadata["cameras"][index]["name"]
    info = _camera_info(capture, name)
    frames = sequence_from_list(capture.metadata["sequence"])
    layout = layout_of(frames)
    pixels = decode_pixels(
        frame_images(capture, name, len(frames)),
        layout,
        info,
        settings,
        calibration.projector.width,
    )
    position = pixels.position
    valid = np.empty(position.shape, dtype=bool)
    threshold_px = settings.filter_threshold_rad * layout.period_px / (2 * np.pi)
    discontinuity_filter(position, threshold_px, settings.filter_max_differing, valid)
    camera = calibration.for_sensor(index, info.width, info.height)
    T_head_cam = calibration.T_head_cams[index]
    points, sensitivity = triangulate(position, valid, camera, T_head_cam, calibration.projector)
    usable_per_exposure = np.array(
        [
            np.count_nonzero(pixels.usable & (1 << e))
            for e in range(len(capture.metadata["exposures_ms"]))
        ]
    )
    valid &= np.isfinite(points[..., 2])
    sensitivity *= pixels.sigma_px  # now the predicted sigma, mm
    return CameraMaps(
        position,
        pixels.modulation,
        pixels.mean,
        pixels.exposure,
        usable_per_exposure,
        pixels.usable,
        valid,
        points,
        sensitivity,
        pixels.sigma_px,
        np.zeros(position.shape, dtype=bool),
    )


def with_stereo(
    maps: list[CameraMaps], calibration: HeadCalibration, max_shift_mm: float
) -> list[CameraMaps]:
    """Each camera's maps with its points re-triangulated against the other camera through
    equal phase where the other camera decoded the spot (see :mod:`headdriver.decoding.stereo`).
    The maps' points and sigma are updated in place (decode made them)."""
    cameras = [
        calibration.for_sensor(i, m.position.shape[1], m.position.shape[0])
        for i, m in enumerate(maps)
    ]
    columns = [np.where(m.valid, m.position, np.nan).astype(np.float32) for m in maps]
    out = []
    for a, b in ((0, 1), (1, 0)):
        m = maps[a]  # its points are NaN wherever it is not valid
        result = stereo_triangulate(
            columns[a],
            m.points,
            cameras[a],
            calibration.T_head_cams[a],
            columns[b],
            cameras[b],
            calibration.T_head_cams[b],
            m.sigma_px,
            maps[b].sigma_px,
            max_shift_mm=max_shift_mm,
            out=(m.points, m.sigma_mm),
        )
        m.valid &= ~result.rejected
        out.append(replace(m, stereo=result.matched))
    return out


def scan_from_maps(
    maps: list[CameraMaps],
    calibration: HeadCalibration,
    metadata: dict,
    normal_baseline_mm: float = DecodeSettings.normal_baseline_mm,
) -> Scan:
    """The valid pixels of every camera as one point list, with grid normals over about
    ``normal_baseline_mm`` (see :class:`DecodeSettings`)."""
    n = int(sum(np.count_nonzero(m.valid) for m in maps))
    points, normals = np.empty((n, 3), np.float32), np.empty((n, 3), np.float32)
    modulation, sigma = np.empty(n, np.float32), np.empty(n, np.float32)
    camera, pixel = np.empty(n, np.uint8), np.empty((n, 2), np.uint16)
    row = 0
    for index, m in enumerate(maps):
        compact_pixels(
            m.valid,
            m.points,
            calibration.T_head_cams[index][:3, 3].astype(np.float32),
            normal_baseline_mm,
            m.modulation,
            m.sigma_mm.astype(np.float32, copy=False),
            index,
            first_rows(m.valid, row),
            points,
            normals,
            modulation,
            sigma,
            camera,
            pixel,
        )
        row += int(np.count_nonzero(m.valid))
    return Scan(points, normals, modulation, sigma, camera, pixel, metadata=metadata)


def _sigma_limit(maps: CameraMaps, settings: DecodeSettings) -> np.ndarray | np.float32:
    """Per pixel, the largest predicted sigma (mm) a point may have to be kept."""
    if settings.triangulation != "stereo":
        return np.float32(settings.max_sigma_mm)
    return np.where(
        maps.stereo, np.float32(settings.max_sigma_mm), np.float32(settings.max_sigma_projector_mm)
    )


def decode_capture(
    capture: RawCapture, calibration: HeadCalibration, settings: DecodeSettings = DecodeSettings()
) -> tuple[Scan, list[CameraMaps]]:
    """The scan of a capture (both cameras merged, head frame) and each camera's maps."""
    calibration.check_cameras(
        tuple(str(c.get("serial", "unknown")) for c in capture.metadata["cameras"])
    )
    maps = [
        decode_camera(capture, i, calibration, settings)
        for i in range(len(capture.metadata["cameras"]))
    ]
    if settings.triangulation == "stereo" and len(maps) == 2:
        maps = with_stereo(maps, calibration, settings.stereo_max_shift_mm)
    for m in maps:
        m.valid &= m.sigma_mm <= _sigma_limit(m, settings)
    metadata = {
        "capture_id": capture.metadata.get("id"),
        "calibration_id": calibration.id,
        "triangulation": settings.triangulation,
    }
    return scan_from_maps(maps, calibration, metadata, settings.normal_baseline_mm), maps
