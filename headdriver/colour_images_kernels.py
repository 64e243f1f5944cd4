"""Compiled per-pixel loop of colour frames: a light's raw frame less the ambient frame, its
saturation, and the mean R, G and B over a window of Bayer cells (numba; docs/decisions/0003
and 0012). One pass: each worker keeps the window's rows of cells in a ring."""

from __future__ import annotations

import numba
import numpy as np

numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]  # type: ignore[attr-defined]  # numba.config sets its attributes at run time

ROWS_PER_TASK = 64
"""Cell rows one parallel task makes (it recomputes the window's rows above them)."""


@numba.njit(cache=True, inline="always")
def _mirror(index: int, size: int) -> int:  # pragma: no cover - compiled
    """An index any distance outside 0..size-1 mirrored without repeating the edge (keeps
    parity)."""
    while index < 0 or index >= size:
        index = -index if index < 0 else 2 * (size - 1) - index
    return index


@numba.njit(cache=True, inline="always")
def _alone(
    raw: np.ndarray, ambient: np.ndarray, full_dn: int, y: int, x: int
) -> tuple[np.int32, bool]:  # pragma: no cover - compiled
    """(raw - ambient at (y, x), whether either reached full_dn)."""
    a, b = raw[y, x], ambient[y, x]
    return np.int32(a) - np.int32(b), (a >= full_dn) | (b >= full_dn)


@numba.njit(cache=True, inline="always")
def _pick(
    index: int, v00: np.int32, v01: np.int32, v10: np.int32, v11: np.int32
) -> np.int32:  # pragma: no cover - compiled
    return v00 if index == 0 else (v01 if index == 1 else (v10 if index == 2 else v11))


@numba.njit(cache=True, inline="always")
def _cell_row(
    raw: np.ndarray,
    ambient: np.ndarray,
    full_dn: int,
    saturated_dn: int,
    red_at: int,
    blue_at: int,
    cy: int,
    out_raw: np.ndarray,
    write: bool,
    cells: np.ndarray,
    marked: np.ndarray,
) -> None:  # pragma: no cover
    """Cell row cy: its pixels' raw - ambient into out_raw (if write; saturated_dn where either
    reached full_dn); cells (w2, 3) float32 its cells' R, G (the mean of two) and B, 0 in a
    cell with a saturated value, where marked (w2,) is 1. A cell past an odd edge mirrors it."""
    h, w = raw.shape
    y0, y1 = 2 * cy, _mirror(2 * cy + 1, h)
    for cx in range(cells.shape[0]):
        x0, x1 = 2 * cx, _mirror(2 * cx + 1, w)
        v00, s00 = _alone(raw, ambient, full_dn, y0, x0)
        v01, s01 = _alone(raw, ambient, full_dn, y0, x1)
        v10, s10 = _alone(raw, ambient, full_dn, y1, x0)
        v11, s11 = _alone(raw, ambient, full_dn, y1, x1)
        if write:
            out_raw[y0, x0] = saturated_dn if s00 else v00
            if x1 > x0:
                out_raw[y0, x1] = saturated_dn if s01 else v01
            if y1 > y0:
                out_raw[y1, x0] = saturated_dn if s10 else v10
                if x1 > x0:
                    out_raw[y1, x1] = saturated_dn if s11 else v11
        saturated = s00 | s01 | s10 | s11
        r, b = (
            np.float32(_pick(red_at, v00, v01, v10, v11)),
            np.float32(_pick(blue_at, v00, v01, v10, v11)),
        )
        green = (np.float32(v00 + v01 + v10 + v11) - r - b) * np.float32(0.5)
        cells[cx, 0], cells[cx, 1], cells[cx, 2] = (0.0, 0.0, 0.0) if saturated else (r, green, b)
        marked[cx] = saturated


@numba.njit(cache=True, inline="always")
def _window_row(
    ring: np.ndarray, ring_marked: np.ndarray, window: int, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """out (w2, 3): the mean of the ring's window rows of cells (window, w2, 3) over window
    cells along each row (edges mirrored), NaN where one of them is marked."""
    w2 = out.shape[0]
    half = window // 2
    inverse = np.float32(1.0 / (window * window))
    down, marked = np.zeros((w2, 3), np.float32), np.zeros(w2, np.uint8)
    for slot in range(window):
        for cx in range(w2):
            down[cx, 0] += ring[slot, cx, 0]
            down[cx, 1] += ring[slot, cx, 1]
            down[cx, 2] += ring[slot, cx, 2]
            marked[cx] |= ring_marked[slot, cx]
    for cx in range(w2):
        r, g, b = np.float32(0.0), np.float32(0.0), np.float32(0.0)
        touched = 0
        for dx in range(-half, half + 1):
            x = cx + dx
            if x < 0 or x >= w2:
                x = _mirror(x, w2)
            r, g, b = r + down[x, 0], g + down[x, 1], b + down[x, 2]
            touched |= marked[x]
        out[cx, 0], out[cx, 1], out[cx, 2] = (
            (np.nan, np.nan, np.nan) if touched else (r * inverse, g * inverse, b * inverse)
        )


@numba.njit(parallel=True, cache=True)
def light_alone(
    raw: np.ndarray,
    ambient: np.ndarray,
    full_dn: int,
    saturated_dn: int,
    red_at: int,
    blue_at: int,
    window: int,
    out_raw: np.ndarray,
    chroma: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """out_raw (h, w) = raw - ambient (both (h, w) uint16), or saturated_dn where either
    reached full_dn; chroma (ceil(h / 2), ceil(w / 2), 3) float32: per 2 x 2 Bayer cell the
    mean R, G, B of the light alone over the window x window cells around it (odd window;
    edges mirrored without repeating the edge cell), NaN where one of those cells held a
    saturated value; not written for window 0. red_at, blue_at: where red and blue are in a
    cell (0 (0, 0), 1 (0, 1), 2 (1, 0), 3 (1, 1))."""
    h2, w2 = (raw.shape[0] + 1) // 2, (raw.shape[1] + 1) // 2
    half, slots = window // 2, max(window, 1)
    for task in numba.prange((h2 + ROWS_PER_TASK - 1) // ROWS_PER_TASK):
        first, last = task * ROWS_PER_TASK, min(h2, (task + 1) * ROWS_PER_TASK)
        ring, ring_marked = np.empty((slots, w2, 3), np.float32), np.empty((slots, w2), np.uint8)
        for row in range(
            first - half, last + half
        ):  # the window's rows above and below made too, not written
            slot = (row - first + half) % slots
            cy = _mirror(row, h2)
            _cell_row(
                raw,
                ambient,
                full_dn,
                saturated_dn,
                red_at,
                blue_at,
                cy,
                out_raw,
                first <= row < last,
                ring[slot],
                ring_marked[slot],
            )
            if (
                window and row - half >= first
            ):  # every row of the window around row - half is in the ring
                _window_row(ring, ring_marked, window, chroma[row - half])
