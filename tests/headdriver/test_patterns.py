"""Pattern sequences decode to the projector coordinate they encode."""

from __future__ import annotations

import numpy as np
import pytest

from headdriver.patterns import (
    PatternFrame,
    SequenceSpec,
    sequence_from_list,
    sequence_to_list,
    standard_sequence,
)


def test_standard_sequence_is_the_designs() -> None:
    frames = standard_sequence(SequenceSpec(), (1280, 800))
    kinds = [f.kind for f in frames]
    assert len(frames) == 16 and kinds.count("phase") == 6 and kinds.count("gray") == 8
    assert kinds[-2:] == ["white", "black"]


def test_phase_frames_give_the_projector_coordinate() -> None:
    frames = [f for f in standard_sequence(SequenceSpec(), (1280, 800)) if f.kind == "phase"]
    stack = np.stack([f.render(1280, 800)[0].astype(float) for f in frames])
    shifts = 2 * np.pi * np.arange(6) / 6
    phase = np.arctan2(
        np.tensordot(np.sin(shifts), stack, 1), np.tensordot(np.cos(shifts), stack, 1)
    )
    expected = np.angle(np.exp(2j * np.pi * np.arange(1280) / 16))
    assert np.abs(np.angle(np.exp(1j * (phase - expected)))).max() < 0.01  # 8-bit quantisation only


def _gray_to_binary(gray: np.ndarray) -> np.ndarray:
    value = gray.copy()
    shift = gray >> 1
    while shift.any():
        value ^= shift
        shift >>= 1
    return value


def test_gray_code_numbers_every_period_and_the_complement_every_half() -> None:
    frames = standard_sequence(SequenceSpec(), (1280, 800))
    gray = [f for f in frames if f.kind == "gray"]
    bits = np.stack([f.render(1280, 800)[0] > 127 for f in gray[:7]]).astype(int)
    code = np.zeros(1280, dtype=int)
    for b in bits:
        code = (code << 1) | b
    np.testing.assert_array_equal(_gray_to_binary(code), np.arange(1280) // 16)
    complementary = gray[7].render(1280, 800)[0] > 127
    half = np.arange(1280) // 8
    np.testing.assert_array_equal(complementary, ((half ^ (half >> 1)) & 1).astype(bool))


def test_sequence_round_trips_through_its_description() -> None:
    frames = standard_sequence(
        SequenceSpec(steps=4, period_px=20, complementary=True, axis="y"), (1280, 800)
    )
    assert sequence_from_list(sequence_to_list(frames)) == frames
    assert (
        frames[0].render(1280, 800).shape == (800, 1280)
        and (frames[0].render(1280, 800)[:, 0] != frames[0].render(1280, 800)[0, 0]).any()
    )


def test_invalid_sequences_are_refused() -> None:
    with pytest.raises(ValueError, match="divide"):
        standard_sequence(SequenceSpec(period_px=17), (1280, 800))
    with pytest.raises(ValueError, match="steps >= 3"):
        PatternFrame("phase", period_px=16, step=0, steps=2)
    with pytest.raises(ValueError, match="unknown field"):
        sequence_from_list([{"kind": "phase", "wavelength": 3}])
