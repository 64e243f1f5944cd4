"""Compiled per-pixel loops of decoding: phase, Gray code, HDR choice, phase filter,
triangulation and normals (numba; docs/decisions/0003-numba-for-pixel-loops.md)."""

from __future__ import annotations

import numba
import numpy as np

numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]  # type: ignore[attr-defined]  # numba.config sets its attributes at run time

TWO_PI = 2.0 * np.pi


@numba.njit(cache=True, inline="always")
def _gray_to_binary(code: int) -> int:  # pragma: no cover - compiled
    value = code
    shift = code >> 1
    while shift:
        value ^= shift
        shift >>= 1
    return value


@numba.njit(cache=True, inline="always")
def _codes_agree(k1: int, k2: int, phi: float) -> bool:  # pragma: no cover - compiled
    """The period code k1 (edges at phase 0) and the half-period code k2 (edges at phase pi)
    agree with each other and the phase: k2 = k1 in the period's first half and k1 + 1 in its
    second; within pi/4 of either code's edges both values are accepted."""
    quarter = 0.25 * np.pi
    if quarter <= phi < 3.0 * quarter:
        return k2 == k1
    if 5.0 * quarter <= phi < 7.0 * quarter:
        return k2 == k1 + 1
    return k2 == k1 or k2 == k1 + 1


@numba.njit(cache=True, inline="always")
def _fringe_sums(
    stack: np.ndarray,
    e: int,
    phase: np.ndarray,
    cos_shift: np.ndarray,
    sin_shift: np.ndarray,
    black_level: float,
    saturation_dn: int,
    y: int,
    x: int,
) -> tuple[float, float, float, bool]:  # pragma: no cover
    """(sin sum, cos sum, mean above black, saturated) of the phase frames of exposure e."""
    s, c, total, saturated = 0.0, 0.0, 0.0, False
    for n in range(phase.shape[0]):
        value = stack[e, phase[n], y, x]
        saturated |= value >= saturation_dn
        value_f = value - black_level
        s += value_f * sin_shift[n]
        c += value_f * cos_shift[n]
        total += value_f
    return s, c, total / phase.shape[0], saturated


@numba.njit(cache=True, inline="always")
def _bit(
    stack: np.ndarray, e: int, frame: int, inverse: int, threshold: float, y: int, x: int
) -> int:  # pragma: no cover - compiled
    """1 where the frame is brighter than its inverse (or than ``threshold``)."""
    if inverse >= 0:
        return 1 if stack[e, frame, y, x] > stack[e, inverse, y, x] else 0
    return 1 if stack[e, frame, y, x] > threshold else 0


@numba.njit(cache=True, inline="always")
def _period_index(
    stack: np.ndarray,
    e: int,
    gray: np.ndarray,
    gray_inverse: np.ndarray,
    complement: int,
    complement_inverse: int,
    white: int,
    black: int,
    mean_dn: float,
    phi: float,
    saturation_dn: int,
    y: int,
    x: int,
) -> int:  # pragma: no cover - compiled
    """The period index of a pixel at exposure e, or -1 (saturated code frames, or codes that
    disagree). With the complementary bit the index comes from whichever code has no edge
    near the pixel's phase, so period edges never jump."""
    threshold = mean_dn
    if white >= 0 and black >= 0:
        if stack[e, white, y, x] >= saturation_dn:
            return -1
        threshold = 0.5 * (stack[e, white, y, x] + stack[e, black, y, x])
    code = 0
    for b in range(gray.shape[0]):
        if stack[e, gray[b], y, x] >= saturation_dn:
            return -1
        code = (code << 1) | _bit(stack, e, gray[b], gray_inverse[b], threshold, y, x)
    k = _gray_to_binary(code)
    if complement < 0:
        return k
    if stack[e, complement, y, x] >= saturation_dn:
        return -1
    k2 = (
        _gray_to_binary(
            (code << 1) | _bit(stack, e, complement, complement_inverse, threshold, y, x)
        )
        + 1
    ) >> 1
    if not _codes_agree(k, k2, phi):
        return -1
    if phi < 0.5 * np.pi:
        return k2
    if phi >= 1.5 * np.pi:
        return k2 - 1
    return k


@numba.njit(parallel=True, fastmath=True, cache=True)
def decode_hdr(
    stack: np.ndarray,
    phase: np.ndarray,
    cos_shift: np.ndarray,
    sin_shift: np.ndarray,
    gray: np.ndarray,
    gray_inverse: np.ndarray,
    complement: int,
    complement_inverse: int,
    white: int,
    black: int,
    period: float,
    projector_length: float,
    edge_margin: float,
    black_level: float,
    saturation_dn: int,
    shot_dn: float,
    read_dn: float,
    min_ratio: float,
    out_x: np.ndarray,
    out_modulation: np.ndarray,
    out_mean: np.ndarray,
    out_exposure: np.ndarray,
    usable: np.ndarray,
    out_sigma_px: np.ndarray,
) -> None:  # pragma: no cover
    """Decode every pixel of one camera from ``stack`` (exposures, frames, h, w) uint16.

    HDR: among the exposures where the pixel is unsaturated and its fringe modulation B is at
    least ``min_ratio`` times the intensity noise sigma_I = sqrt(A * shot_dn + read_dn^2)
    (the camera's photon transfer), the one with the highest B whose Gray code decodes wins.
    Writes the absolute projector column ``out_x`` (px, pixel-centre convention; NaN: none,
    also within ``edge_margin`` px of the projector image's edges, where the blurred fringes
    are cut off), B and A (DN above black) and the exposure index (-1: none). ``usable``
    (h, w) uint8 gets a bit per exposure that passed the saturation and noise test alone.
    ``out_sigma_px``: the column's predicted 1 sigma (projector px) from the phase noise of
    N steps, sqrt(2 / N) sigma_I / B in radians (NaN: none).
    """
    exposures, frames, h, w = stack.shape
    steps = phase.shape[0]
    px_per_rad = np.sqrt(2.0 / steps) * period / TWO_PI
    for y in numba.prange(h):
        sums = np.empty((exposures, 4))
        for x in range(w):
            out_x[y, x], out_modulation[y, x], out_mean[y, x], out_exposure[y, x] = (
                np.nan,
                0.0,
                0.0,
                -1,
            )
            out_sigma_px[y, x] = np.nan
            candidates = 0
            for e in range(exposures):
                s, c, a, saturated = _fringe_sums(
                    stack, e, phase, cos_shift, sin_shift, black_level, saturation_dn, y, x
                )
                b = 2.0 / steps * np.sqrt(s * s + c * c)
                sums[e, 0], sums[e, 1], sums[e, 2], sums[e, 3] = s, c, a, b
                if not saturated and b >= min_ratio * np.sqrt(
                    max(a, 0.0) * shot_dn + read_dn * read_dn
                ):
                    candidates |= 1 << e
            usable[y, x] = candidates
            while candidates:
                best, best_b = -1, -1.0
                for e in range(exposures):
                    if candidates & (1 << e) and sums[e, 3] > best_b:
                        best, best_b = e, sums[e, 3]
                candidates &= ~(1 << best)
                phi = np.arctan2(sums[best, 0], sums[best, 1])
                if phi < 0.0:
                    phi += TWO_PI
                k = _period_index(
                    stack,
                    best,
                    gray,
                    gray_inverse,
                    complement,
                    complement_inverse,
                    white,
                    black,
                    sums[best, 2] + black_level,
                    phi,
                    saturation_dn,
                    y,
                    x,
                )
                if k < 0:
                    continue
                position = period * (k + phi / TWO_PI)
                if edge_margin <= position <= projector_length - 1.0 - edge_margin:
                    out_x[y, x], out_modulation[y, x], out_mean[y, x], out_exposure[y, x] = (
                        position,
                        best_b,
                        sums[best, 2],
                        best,
                    )
                    noise = np.sqrt(max(sums[best, 2], 0.0) * shot_dn + read_dn * read_dn)
                    out_sigma_px[y, x] = px_per_rad * noise / best_b
                break


PAIRS = ((0, 1), (1, 0), (1, 1), (1, -1))
"""Opposite-neighbour pairs (dy, dx): left-right, up-down and the two diagonals."""


@numba.njit(parallel=True, cache=True)
def discontinuity_filter(
    position: np.ndarray, threshold_px: float, max_differing: int, out_valid: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Mask pixels whose projector coordinate differs by more than ``threshold_px`` from what
    more than ``max_differing`` of their four opposite-neighbour pairs predict (the pair's
    mean: exact on any smooth slope, at any sampling): the scattered points of glossy edges,
    wrongly unwrapped periods, mixed pixels at steps. Pairs with a missing side are skipped
    and the allowance shrinks with them (at borders and holes)."""
    h, w = position.shape
    for y in numba.prange(h):
        for x in range(w):
            centre = position[y, x]
            if not np.isfinite(centre):
                out_valid[y, x] = False
                continue
            differing, complete = 0, 0
            for dy, dx in PAIRS:
                y1, x1, y2, x2 = y - dy, x - dx, y + dy, x + dx
                if 0 <= y1 < h and 0 <= y2 < h and 0 <= x1 < w and 0 <= x2 < w:
                    a, b = position[y1, x1], position[y2, x2]
                    if np.isfinite(a) and np.isfinite(b):
                        complete += 1
                        if abs(centre - 0.5 * (a + b)) > threshold_px:
                            differing += 1
            out_valid[y, x] = differing * 4 <= max_differing * complete
