"""Per-pixel statistics of an N-step phase-shifted fringe sequence: mean, modulation, wrapped
phase, and the intensity noise estimated from the data alone (:func:`fringe_statistics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FringeStatistics:
    """Per-pixel maps (h, w) float32: ``mean`` A, ``modulation`` B, ``phase`` in [-pi, pi),
    ``noise`` (the fit residual's sigma, NaN for N = 3)."""

    mean: np.ndarray
    modulation: np.ndarray
    phase: np.ndarray
    noise: np.ndarray


def fringe_statistics(frames: np.ndarray, *, black_level: float = 0.0) -> FringeStatistics:
    """Statistics of ``frames`` (N, h, w) (any real dtype) taken at shifts 2 pi n / N.

    For frames ``I_n = A + B cos(phi - 2 pi n / N)``: mean intensity A, modulation B, wrapped
    phase phi, and the residual of the per-pixel sinusoid fit, which (with N - 3 degrees of
    freedom, N > 3) estimates the intensity noise sigma_I. ``black_level`` is subtracted from
    the mean. Inputs are not modified.
    """
    steps = frames.shape[0]
    if steps < 3:
        raise ValueError(f"phase shifting needs at least 3 frames, got {steps}")
    shifts = 2.0 * np.pi * np.arange(steps) / steps
    data = frames.astype(np.float32)
    mean = data.mean(axis=0)
    s = np.tensordot(np.sin(shifts).astype(np.float32), data, axes=1)
    c = np.tensordot(np.cos(shifts).astype(np.float32), data, axes=1)
    modulation = 2.0 / steps * np.hypot(s, c)
    phase = np.arctan2(s, c)
    residual = np.zeros_like(mean)
    for n, shift in enumerate(shifts):
        fitted = mean + modulation * np.cos(phase - np.float32(shift))
        residual += (data[n] - fitted) ** 2
    noise = np.sqrt(residual / (steps - 3)) if steps > 3 else np.full_like(mean, np.nan)
    return FringeStatistics(mean - np.float32(black_level), modulation, phase, noise)
