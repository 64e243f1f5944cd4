"""Which frames of a capture's pattern sequence play which role in decoding.

Works for any sequence described as data (headdriver.patterns): N >= 3 phase steps of one
period, a reflected Gray code numbering the periods (with or without inverse frames, in any
order), an optional complementary bit at half a period, optional white and black frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from headdriver.patterns import PatternFrame


class SequenceError(ValueError):
    """The capture's sequence cannot be decoded; the message says what is missing."""


@dataclass(frozen=True)
class SequenceLayout:
    """Frame indices by role; -1 where a frame is absent.

    ``phase`` (N,) and ``shifts`` (N,) rad; ``gray`` / ``gray_inverse`` (bits,) most
    significant first; ``complement`` / ``complement_inverse``; ``white``, ``black``.
    """

    axis: str
    period_px: int
    phase: np.ndarray
    shifts: np.ndarray
    gray: np.ndarray
    gray_inverse: np.ndarray
    complement: int
    complement_inverse: int
    white: int
    black: int

    @property
    def steps(self) -> int:
        return len(self.phase)


def _index(frames: tuple[PatternFrame, ...], **match: object) -> int:
    hits = [i for i, f in enumerate(frames) if all(getattr(f, k) == v for k, v in match.items())]
    return hits[0] if hits else -1


def layout_of(frames: tuple[PatternFrame, ...], axis: str = "x") -> SequenceLayout:
    """The decoding layout of ``frames`` for stripes along ``axis``."""
    phase = [i for i, f in enumerate(frames) if f.kind == "phase" and f.axis == axis]
    if len(phase) < 3:
        raise SequenceError(
            f"the sequence has {len(phase)} phase frames along {axis}; at least 3 are needed"
        )
    period, steps = frames[phase[0]].period_px, frames[phase[0]].steps
    if any(frames[i].period_px != period or frames[i].steps != steps for i in phase):
        raise SequenceError(
            "phase frames of more than one period or step count: decode one group at a time"
        )
    if sorted(frames[i].step for i in phase) != list(range(steps)):
        raise SequenceError(
            f"phase steps are incomplete: have {sorted(frames[i].step for i in phase)} of {steps}"
        )
    phase.sort(key=lambda i: frames[i].step)
    main = [f for f in frames if f.kind == "gray" and f.axis == axis and f.code_width_px == period]
    if not main:
        raise SequenceError(f"no Gray code numbers the {period} px periods along {axis}")
    bits = main[0].bits
    gray = np.array(
        [
            _index(frames, kind="gray", axis=axis, code_width_px=period, bit=b, inverse=False)
            for b in range(bits)
        ]
    )
    if (gray < 0).any():
        raise SequenceError(
            f"Gray code bits missing: {np.flatnonzero(gray < 0).tolist()} of {bits}"
        )
    inverse = np.array(
        [
            _index(frames, kind="gray", axis=axis, code_width_px=period, bit=b, inverse=True)
            for b in range(bits)
        ]
    )
    half = period // 2
    return SequenceLayout(
        axis,
        period,
        np.array(phase),
        2 * np.pi * np.array([frames[i].step for i in phase]) / steps,
        gray,
        inverse,
        _index(frames, kind="gray", axis=axis, code_width_px=half, bit=bits, inverse=False),
        _index(frames, kind="gray", axis=axis, code_width_px=half, bit=bits, inverse=True),
        _index(frames, kind="white"),
        _index(frames, kind="black"),
    )
