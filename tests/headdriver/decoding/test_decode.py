"""Decoding recovers the projector coordinate a pixel saw, and the 3D point behind it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from headdriver.decoding.decode_kernels import decode_hdr, discontinuity_filter
from headdriver.patterns import PatternFrame, SequenceSpec, standard_sequence
from headdriver.scan import Scan
from headdriver.sequence_layout import SequenceError, layout_of

WIDTH = 1280


def _images(
    frames: tuple[PatternFrame, ...],
    x_true: np.ndarray,
    *,
    white: float,
    black: float,
    noise: float,
    seed: int = 0,
) -> np.ndarray:
    """Ideal camera images (frames, h, w) uint16 of a scene seeing projector column x_true."""
    rng = np.random.default_rng(seed)
    out = np.empty((len(frames),) + x_true.shape, dtype=np.uint16)
    columns = np.arange(WIDTH)
    for i, frame in enumerate(frames):
        profile = frame.profile(WIDTH) if frame.axis == "x" else np.zeros(WIDTH)
        if frame.kind == "phase":
            value = 0.5 + 0.5 * np.cos(
                2 * np.pi * x_true / frame.period_px - 2 * np.pi * frame.step / frame.steps
            )
        else:
            value = np.interp(x_true, columns, profile)
        image = black + (white - black) * value + noise * rng.standard_normal(x_true.shape)
        out[i] = np.clip(np.round(image + 64), 0, 4095)
    return out


def _decode(frames, images, *, min_ratio: float = 5.0, edge_margin: float = 0.0):
    layout = layout_of(frames)
    stack = images[None] if images.ndim == 3 else images
    shape = stack.shape[2:]
    position, modulation, mean = (np.empty(shape, np.float32) for _ in range(3))
    exposure, usable, sigma_px = (
        np.empty(shape, np.int8),
        np.empty(shape, np.uint8),
        np.empty(shape, np.float32),
    )
    decode_hdr(
        stack,
        layout.phase,
        np.cos(layout.shifts),
        np.sin(layout.shifts),
        layout.gray,
        layout.gray_inverse,
        layout.complement,
        layout.complement_inverse,
        layout.white,
        layout.black,
        float(layout.period_px),
        float(WIDTH),
        edge_margin,
        64.0,
        4095,
        0.27,
        2.7,
        min_ratio,
        position,
        modulation,
        mean,
        exposure,
        usable,
        sigma_px,
    )
    return position, modulation, exposure


def test_every_projector_column_is_recovered_without_period_jumps() -> None:
    frames = standard_sequence(SequenceSpec(), (WIDTH, 800))
    x_true = np.linspace(2.0, 1277.0, 60000).reshape(
        200, 300
    )  # crosses every period edge many times
    images = _images(frames, x_true, white=3000, black=100, noise=8.0)
    position, _, _ = _decode(frames, images)
    error = position - x_true
    assert np.isfinite(position).all()
    assert np.abs(error).max() < 0.3  # no jump of a period (16 px) or half a period anywhere
    assert np.sqrt(np.mean(error**2)) < 0.05


@pytest.mark.parametrize(
    "steps, complementary, inverse", [(3, True, False), (4, False, True), (8, True, True)]
)
def test_other_sequences_in_any_order(steps: int, complementary: bool, inverse: bool) -> None:
    frames = list(
        standard_sequence(SequenceSpec(steps=steps, complementary=complementary), (WIDTH, 800))
    )
    if inverse:
        frames += [
            PatternFrame(
                "gray", f.axis, code_width_px=f.code_width_px, bit=f.bit, bits=f.bits, inverse=True
            )
            for f in frames
            if f.kind == "gray"
        ]
    order = np.random.default_rng(steps).permutation(len(frames))
    frames = tuple(frames[i] for i in order)
    # 0.4 projector px per camera pixel, as the design's head sees a flat wall
    x_true = (20.0 + 0.4 * np.arange(3000, dtype=float)).reshape(1, -1).repeat(20, axis=0)
    position, _, _ = _decode(frames, _images(frames, x_true, white=3000, black=100, noise=3.0))
    valid = np.empty(position.shape, dtype=bool)
    discontinuity_filter(position.astype(np.float32), 2.5, 1, valid)
    wrong = valid & (np.abs(position - x_true) > 0.5)
    assert wrong.mean() == 0.0
    # a plain Gray code's edges sit on the phase wraps: the pixels there come out a period off
    # and the filter drops them; the complementary bit keeps them
    assert valid.mean() > (0.999 if complementary else 0.9)


def test_hdr_takes_the_brightest_unsaturated_exposure() -> None:
    frames = standard_sequence(SequenceSpec(), (WIDTH, 800))
    x_true = np.linspace(100.0, 1100.0, 4000).reshape(40, 100)
    bright = np.zeros(x_true.shape, bool)
    bright[:, 50:] = True  # a glossy half: the long exposure saturates there
    short = _images(frames, x_true, white=1000, black=20, noise=3.0, seed=1)
    long_ = _images(frames, x_true, white=4000, black=80, noise=5.0, seed=2)
    long_[:, bright] = np.where(long_[:, bright] > 2000, 4095, long_[:, bright])
    position, _, exposure = _decode(frames, np.stack([short, long_]))
    assert (exposure[:, :50] == 1).all() and (exposure[:, 50:] == 0).all()
    assert np.abs(position - x_true).max() < 0.3


def test_noise_alone_is_not_decoded() -> None:
    frames = standard_sequence(SequenceSpec(), (WIDTH, 800))
    rng = np.random.default_rng(7)
    images = np.clip(64 + 200 + 15 * rng.standard_normal((len(frames), 200, 300)), 0, 4095).astype(
        np.uint16
    )
    position, _, _ = _decode(frames, images)
    assert np.isfinite(position).mean() < 1e-4


def test_discontinuity_filter_masks_scattered_pixels_and_keeps_smooth_slopes() -> None:
    position = np.tile(
        np.linspace(100, 300, 200, dtype=np.float32), (100, 1)
    )  # 1 px per pixel: a slope
    rng = np.random.default_rng(3)
    scattered = rng.random(position.shape) < 0.01
    position[scattered] += rng.uniform(5, 50, scattered.sum()).astype(np.float32)
    valid = np.empty(position.shape, dtype=bool)
    discontinuity_filter(position, 2.5, 1, valid)
    assert not valid[scattered].any()
    assert valid[~scattered].mean() > 0.98


def test_sequence_without_enough_frames_is_refused() -> None:
    frames = tuple(
        f
        for f in standard_sequence(SequenceSpec(), (WIDTH, 800))
        if not (f.kind == "gray" and f.bit == 2)
    )
    with pytest.raises(SequenceError, match="Gray code bits missing"):
        layout_of(frames)


def test_scan_ply_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    n = 500
    scan = Scan(
        rng.normal(0, 100, (n, 3)).astype(np.float32),
        rng.normal(0, 1, (n, 3)).astype(np.float32),
        rng.uniform(0, 500, n).astype(np.float32),
        rng.uniform(0, 0.1, n).astype(np.float32),
        rng.integers(0, 2, n).astype(np.uint8),
        rng.integers(0, 3000, (n, 2)).astype(np.uint16),
    )
    back = Scan.load_ply(scan.save_ply(tmp_path / "scan.ply"))
    for name in ("points", "normals", "modulation", "sigma_mm", "camera", "pixel"):
        np.testing.assert_array_equal(getattr(back, name), getattr(scan, name))
    assert back.lab is None
    coloured = scan.with_colour(
        np.column_stack([rng.uniform(0, 100, n), rng.normal(0, 30, (n, 2))])
    )
    back = Scan.load_ply(coloured.save_ply(tmp_path / "coloured.ply"))
    np.testing.assert_array_equal(back.lab, coloured.lab)
    np.testing.assert_array_equal(back.points, scan.points)
    from headdriver.scan import read_ply_columns

    xyz, missing = read_ply_columns(
        tmp_path / "scan.ply", ("x", "y", "z"), ("cielab_l", "cielab_a", "cielab_b")
    )
    np.testing.assert_array_equal(xyz, scan.points)
    assert missing is None  # no colour before colour
    with pytest.raises(ValueError, match="not consecutive"):
        read_ply_columns(tmp_path / "scan.ply", ("x", "nx"))
    data = (tmp_path / "coloured.ply").read_bytes()
    (tmp_path / "cut.ply").write_bytes(data[:-100])
    with pytest.raises(ValueError, match="cut short"):
        Scan.load_ply(tmp_path / "cut.ply")


def test_an_8_bit_capture_from_elsewhere_decodes(tmp_path: Path) -> None:
    """A capture folder written by another system: 8-bit images, frames in its own order,
    inverse Gray frames, no EMVA data: the decoder reads its description and decodes it."""
    import json

    import cv2

    from headdriver.capture_io import read_capture
    from headdriver.decoding.decode import DecodeSettings, _camera_info, decode_pixels, load_stack
    from headdriver.patterns import sequence_from_list, sequence_to_list

    frames = list(standard_sequence(SequenceSpec(steps=4), (WIDTH, 800)))
    frames += [
        PatternFrame("gray", code_width_px=f.code_width_px, bit=f.bit, bits=f.bits, inverse=True)
        for f in frames
        if f.kind == "gray"
    ]
    frames = tuple(frames[i] for i in np.random.default_rng(4).permutation(len(frames)))
    x_true = np.linspace(30.0, 1240.0, 12000).reshape(60, 200)
    images = np.clip(
        _images(frames, x_true, white=3000, black=100, noise=3.0) / 16.0, 0, 255
    ).astype(np.uint8)
    (tmp_path / "cam0").mkdir()
    records = []
    for i, image in enumerate(images):
        cv2.imwrite(str(tmp_path / f"cam0/f{i}.png"), image)
        records.append(
            {
                "file": f"cam0/f{i}.png",
                "camera": "cam0",
                "kind": "fringe",
                "exposure_ms": 10.0,
                "pattern_index": i,
            }
        )
    document = {
        "format": "scancell-raw-capture",
        "version": 1,
        "exposures_ms": [10.0],
        "sequence": sequence_to_list(frames),
        "cameras": [{"name": "cam0", "width": 200, "height": 60, "bit_depth": 8}],
        "frames": records,
    }
    (tmp_path / "capture.json").write_text(json.dumps(document))
    capture = read_capture(tmp_path)
    decoded_frames = sequence_from_list(capture.metadata["sequence"])
    stack = load_stack(capture, "cam0", len(decoded_frames))
    position = decode_pixels(
        stack, layout_of(decoded_frames), _camera_info(capture, "cam0"), DecodeSettings(), WIDTH
    ).position
    decoded = np.isfinite(position)
    assert decoded.mean() > 0.9
    assert (
        np.abs(position[decoded] - x_true[decoded]).max() < 0.6
    )  # 8-bit quantisation, no wrong periods


def test_a_calibration_of_other_cameras_is_refused(tmp_path: Path) -> None:
    """A calibration names the cameras it was made with; a capture from other cameras
    (another head, a swapped camera) is refused with both serials named, before decoding."""
    from headdriver.calibration.file import CalibrationFileError, HeadCalibration
    from headdriver.camera_model import CameraModel

    camera = CameraModel(200, 60, 300.0, 300.0, 100.0, 30.0)
    calibration = HeadCalibration(
        "head-test", (camera, camera), (np.eye(4), np.eye(4)), camera, {}, ("CAM-A", "CAM-B")
    )
    back = HeadCalibration.load(calibration.save(tmp_path / "head.json"))
    assert back.camera_serials == ("CAM-A", "CAM-B")
    back.check_cameras(("CAM-A", "CAM-B"))
    back.check_cameras(
        ("unknown", "unknown")
    )  # a capture from elsewhere without serials: not checked
    with pytest.raises(CalibrationFileError, match="CAM-A, CAM-B.*CAM-A, CAM-C"):
        back.check_cameras(("CAM-A", "CAM-C"))
