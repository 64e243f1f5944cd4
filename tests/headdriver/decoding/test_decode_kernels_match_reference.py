"""The compiled decoder and the plain numpy reference agree on a virtual capture."""

from __future__ import annotations

import numpy as np

from cell.measure.acquire import MeasurementSettings, acquire
from headdriver.decoding.decode import DecodeSettings, _camera_info, decode_pixels, load_stack
from headdriver.decoding.decode_kernels import discontinuity_filter
from headdriver.decoding.decode_reference import (
    decode_hdr_reference,
    discontinuity_filter_reference,
    triangulate_reference,
)
from headdriver.decoding.triangulation import triangulate
from headdriver.patterns import sequence_from_list
from headdriver.sequence_layout import layout_of


def test_compiled_decoder_matches_the_numpy_reference(cell_facing) -> None:
    devices, truth, _ = cell_facing(0.12, 8, 590.0, 470.0)
    capture = acquire(devices, MeasurementSettings())
    frames = sequence_from_list(capture.metadata["sequence"])
    layout, info, settings = layout_of(frames), _camera_info(capture, "cam0"), DecodeSettings()
    stack = load_stack(capture, "cam0", len(frames))
    pixels = decode_pixels(stack, layout, info, settings, 1280)
    position, exposure = pixels.position, pixels.exposure
    reference = decode_hdr_reference(
        stack,
        layout,
        projector_length=1280,
        edge_margin=settings.edge_margin_px,
        black_level=info.black_level_dn,
        saturation_dn=4095,
        shot_dn=1 / info.electrons_per_dn,
        read_dn=info.read_noise_e / info.electrons_per_dn,
        min_ratio=settings.min_modulation_to_noise,
    )
    both = np.isfinite(position) & np.isfinite(reference[0])
    assert np.isfinite(position).mean() > 0.4
    assert (
        np.isfinite(position) != np.isfinite(reference[0])
    ).mean() < 1e-3  # float rounding at thresholds
    np.testing.assert_allclose(position[both], reference[0][both], atol=1e-3)
    assert (exposure[both] == reference[3][both]).mean() > 0.999
    same = both & (
        exposure == reference[3]
    )  # the predicted column noise: sqrt(2 / N) sigma_I / B, in px
    sigma_i = info.noise_dn(reference[2][same] + info.black_level_dn)
    expected_sigma = (
        np.sqrt(2 / layout.steps) * sigma_i / reference[1][same] * layout.period_px / (2 * np.pi)
    )
    np.testing.assert_allclose(pixels.sigma_px[same], expected_sigma, rtol=1e-3)
    assert np.isnan(pixels.sigma_px[~np.isfinite(position)]).all()
    valid = np.empty(position.shape, dtype=bool)
    discontinuity_filter(position, 2.5, 1, valid)
    np.testing.assert_array_equal(valid, discontinuity_filter_reference(position, 2.5, 1))
    head = truth.head
    camera = head.cameras[0].resampled(info.width, info.height)
    points, _ = triangulate(position, valid, camera, head.T_head_cams[0], head.projector)
    expected = triangulate_reference(position, valid, camera, head.T_head_cams[0], head.projector)
    finite = np.isfinite(points[..., 2])
    np.testing.assert_array_equal(finite, np.isfinite(expected[..., 2]))
    np.testing.assert_allclose(points[finite], expected[finite], atol=1e-3)
