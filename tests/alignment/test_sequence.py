"""A sequence of four overlapping relief measurements, each off by the arm's error (about a
millimetre and half a degree): aligned one by one against what is already aligned, every
measurement lands within 0.01 mm RMS of where it belongs (the first one is the anchor)."""

from __future__ import annotations

import numpy as np

from alignment.sequence import align_sequence, moved

from relief import misalignment, relief, rms_error_mm

SPANS = ((0.0, 150.0), (90.0, 240.0), (180.0, 330.0), (270.0, 420.0))


def test_each_measurement_lands_where_it_belongs() -> None:
    truth = [relief(x0, x1, seed=k) for k, (x0, x1) in enumerate(SPANS)]
    offsets = [np.eye(4)] + [misalignment(10 + k) for k in range(1, len(SPANS))]
    result = align_sequence([moved(cloud, T) for cloud, T in zip(truth, offsets, strict=True)])
    errors = [
        rms_error_mm(result.corrections[k], offsets[k], truth[k].points) for k in range(len(SPANS))
    ]
    before = [rms_error_mm(np.eye(4), offsets[k], truth[k].points) for k in range(len(SPANS))]
    assert min(before[1:]) > 1.0 and max(errors) <= 0.01, (before, errors)
    assert result.results[0] is None and not result.flagged


def test_a_measurement_that_overlaps_nothing_is_flagged_and_left_alone() -> None:
    first, apart = relief(0.0, 100.0, seed=1), relief(300.0, 400.0, seed=2)
    result = align_sequence([first, apart])
    assert (
        np.array_equal(result.corrections[1], np.eye(4)) and "overlaps nothing" in result.flagged[1]
    )
