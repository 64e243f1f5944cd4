"""Pattern sequences for fringe projection: N-step phase shifting, Gray code with a
complementary bit, white and black references.

A sequence is data: a tuple of :class:`PatternFrame` that renders to projector images and is
written into every capture, so a decoder can read captures made with any sequence.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

FrameKind = Literal["phase", "gray", "white", "black"]
Axis = Literal["x", "y"]


@dataclass(frozen=True)
class PatternFrame:
    """One projected image, described well enough to be regenerated and decoded.

    Conventions (projector pixels, pixel centres at integers):

    - ``phase`` frame ``step`` n of N: ``I(x) = 0.5 + 0.5 cos(2 pi x / period - 2 pi n / N)``,
      so the wrapped phase is ``atan2(sum I_n sin d_n, sum I_n cos d_n)`` with
      ``d_n = 2 pi n / N`` and equals ``2 pi x / period`` (mod 2 pi).
    - ``gray`` frame: bit ``bit`` (0 = most significant) of the reflected Gray code of the
      word index ``floor(x / code_width_px)``, ``bits`` wide; white where the bit is 1 (or 0
      if ``inverse``). The main code has one word per fringe period; the complementary frame
      is the last bit of a code with words of half a period, so decoding needs no period-edge
      luck.
    - ``axis`` ``x`` means the pattern varies along projector x (vertical stripes); ``y``
      along y.
    """

    kind: FrameKind
    axis: Axis = "x"
    period_px: int = 0
    step: int = 0
    steps: int = 0
    code_width_px: int = 0
    bit: int = 0
    bits: int = 0
    inverse: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("phase", "gray", "white", "black"):
            raise ValueError(f"pattern kind must be phase, gray, white or black, got {self.kind!r}")
        if self.axis not in ("x", "y"):
            raise ValueError(f"pattern axis must be 'x' or 'y', got {self.axis!r}")
        if self.kind == "phase" and (
            self.period_px < 2 or self.steps < 3 or not 0 <= self.step < self.steps
        ):
            raise ValueError(
                f"phase frame needs period_px >= 2, steps >= 3, 0 <= step < steps: {self}"
            )
        if self.kind == "gray" and (self.code_width_px < 1 or not 0 <= self.bit < self.bits):
            raise ValueError(f"gray frame needs code_width_px >= 1 and 0 <= bit < bits: {self}")

    def profile(self, length: int) -> np.ndarray:
        """Intensity in [0, 1] along the frame's axis at pixels 0..length-1, (length,) float64."""
        x = np.arange(length, dtype=np.float64)
        if self.kind == "white":
            return np.ones(length)
        if self.kind == "black":
            return np.zeros(length)
        if self.kind == "phase":
            return 0.5 + 0.5 * np.cos(
                2 * np.pi * x / self.period_px - 2 * np.pi * self.step / self.steps
            )
        word = np.arange(length) // self.code_width_px
        gray = word ^ (word >> 1)
        on = (gray >> (self.bits - 1 - self.bit)) & 1
        return (1 - on if self.inverse else on).astype(np.float64)

    def render(self, width: int, height: int) -> np.ndarray:
        """The projector image (height, width) uint8."""
        length = width if self.axis == "x" else height
        line = np.clip(np.round(self.profile(length) * 255.0), 0, 255).astype(np.uint8)
        if self.axis == "x":
            return np.broadcast_to(line[None, :], (height, width)).copy()
        return np.broadcast_to(line[:, None], (height, width)).copy()

    def to_dict(self) -> dict:
        """The frame's fields as a dict, defaults left out (``kind`` and ``axis`` always)."""
        return {k: v for k, v in asdict(self).items() if v or k in ("kind", "axis")}


@dataclass(frozen=True)
class SequenceSpec:
    """What a standard sequence contains; the defaults are the design's."""

    steps: int = 6
    period_px: int = 16
    complementary: bool = True
    axis: Axis = "x"

    def gray_bits(self, projector_length_px: int) -> int:
        """Bits needed to number every fringe period along the axis."""
        return max(1, math.ceil(math.log2(math.ceil(projector_length_px / self.period_px))))


def standard_sequence(
    spec: SequenceSpec, projector_size: tuple[int, int]
) -> tuple[PatternFrame, ...]:
    """Phase steps, Gray code (plus complementary bit), white, black: 16 frames by default."""
    length = projector_size[0] if spec.axis == "x" else projector_size[1]
    if length % spec.period_px:
        raise ValueError(f"period {spec.period_px} px must divide the projector's {length} px")
    bits = spec.gray_bits(length)
    frames = [
        PatternFrame("phase", spec.axis, spec.period_px, n, spec.steps) for n in range(spec.steps)
    ]
    frames += [
        PatternFrame("gray", spec.axis, code_width_px=spec.period_px, bit=b, bits=bits)
        for b in range(bits)
    ]
    if spec.complementary:
        if spec.period_px % 2:
            raise ValueError("a complementary Gray code needs an even fringe period")
        half = spec.period_px // 2
        frames.append(PatternFrame("gray", spec.axis, code_width_px=half, bit=bits, bits=bits + 1))
    return tuple(frames) + (PatternFrame("white"), PatternFrame("black"))


def sequence_to_list(frames: tuple[PatternFrame, ...]) -> list[dict]:
    """``frames`` as JSON-ready dicts (what a capture's ``sequence`` holds)."""
    return [f.to_dict() for f in frames]


def sequence_from_list(items: list[dict]) -> tuple[PatternFrame, ...]:
    """The sequence :func:`sequence_to_list` wrote (ValueError on an unknown field)."""
    try:
        return tuple(PatternFrame(**item) for item in items)
    except TypeError as exc:
        raise ValueError(f"pattern sequence entry has an unknown field: {exc}") from exc
