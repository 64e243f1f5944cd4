"""Compiled per-pixel loop of colour frames: a light's raw frame less the ambient frame, its
saturation, and each Bayer cell's mean R, G and B (numba; docs/decisions/0003 and 0012)."""

from __future__ import annotations

import numba
import numpy as np

numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]


@numba.njit(cache=True, inline="always")
def reflect_101(index, size):  # pragma: no cover - compiled
    """An index one step outside 0..size-1 mirrored without repeating the edge (keeps parity)."""
    if index < 0:
        return -index
    if index >= size:
        return 2 * (size - 1) - index
    return index


@numba.njit(cache=True, inline="always")
def _alone(raw, ambient, full_dn, y, x):  # pragma: no cover - compiled
    """(raw - ambient at (y, x), whether either reached full_dn)."""
    a, b = raw[y, x], ambient[y, x]
    return np.int32(a) - np.int32(b), (a >= full_dn) | (b >= full_dn)


@numba.njit(parallel=True, cache=True)
def light_alone_cells(raw, ambient, full_dn, saturated_dn, red_at, blue_at, out_raw, cells, cell_saturated):  # pragma: no cover
    """out_raw (h, w) = raw - ambient (both (h, w) uint16), or saturated_dn where either
    reached full_dn; per 2 x 2 Bayer cell (cy, cx) of cells (ceil(h / 2), ceil(w / 2), 3):
    its R, G (the mean of two) and B (a cell past an odd edge mirrors it; 0 where one of
    its values saturated); cell_saturated (ceil(h / 2), ceil(w / 2)) uint8: 1 there.
    red_at, blue_at: where red and blue are in a cell (0 (0, 0), 1 (0, 1), 2 (1, 0), 3 (1, 1))."""
    h, w = raw.shape
    for cy in numba.prange(cells.shape[0]):
        y0, y1 = 2 * cy, reflect_101(2 * cy + 1, h)
        for cx in range(cells.shape[1]):
            x0, x1 = 2 * cx, reflect_101(2 * cx + 1, w)
            v00, s00 = _alone(raw, ambient, full_dn, y0, x0)
            v01, s01 = _alone(raw, ambient, full_dn, y0, x1)
            v10, s10 = _alone(raw, ambient, full_dn, y1, x0)
            v11, s11 = _alone(raw, ambient, full_dn, y1, x1)
            out_raw[y0, x0] = saturated_dn if s00 else v00
            if x1 > x0:
                out_raw[y0, x1] = saturated_dn if s01 else v01
            if y1 > y0:
                out_raw[y1, x0] = saturated_dn if s10 else v10
                if x1 > x0:
                    out_raw[y1, x1] = saturated_dn if s11 else v11
            saturated = s00 | s01 | s10 | s11
            total = np.float32(v00 + v01 + v10 + v11)
            r = _pick(red_at, v00, v01, v10, v11)
            b = _pick(blue_at, v00, v01, v10, v11)
            cells[cy, cx, 0] = 0.0 if saturated else np.float32(r)
            cells[cy, cx, 1] = 0.0 if saturated else (total - np.float32(r) - np.float32(b)) * np.float32(0.5)
            cells[cy, cx, 2] = 0.0 if saturated else np.float32(b)
            cell_saturated[cy, cx] = saturated


@numba.njit(cache=True, inline="always")
def _pick(index, v00, v01, v10, v11):  # pragma: no cover - compiled
    return v00 if index == 0 else (v01 if index == 1 else (v10 if index == 2 else v11))


@numba.njit(parallel=True, cache=True)
def window_means(cells, cell_saturated, window, out):  # pragma: no cover - compiled
    """out (h2, w2, 3) float32: the mean of cells (h2, w2, 3) over the window x window cells
    around each (odd window; edges mirrored without repeating the edge cell), NaN where one
    of them is marked in cell_saturated (h2, w2). Summed down the window's rows, then along."""
    h2, w2 = cell_saturated.shape
    half = window // 2
    inverse = np.float32(1.0 / (window * window))
    for cy in numba.prange(h2):
        down, marked = np.zeros((w2, 3), np.float32), np.zeros(w2, np.uint8)
        for dy in range(-half, half + 1):
            y = _mirror_far(cy + dy, h2)
            for cx in range(w2):
                down[cx, 0] += cells[y, cx, 0]
                down[cx, 1] += cells[y, cx, 1]
                down[cx, 2] += cells[y, cx, 2]
                marked[cx] |= cell_saturated[y, cx]
        for cx in range(w2):
            r, g, b = np.float32(0.0), np.float32(0.0), np.float32(0.0)
            touched = 0
            for dx in range(-half, half + 1):
                x = cx + dx
                if x < 0 or x >= w2:
                    x = _mirror_far(x, w2)
                r, g, b = r + down[x, 0], g + down[x, 1], b + down[x, 2]
                touched |= marked[x]
            if touched:
                out[cy, cx, 0], out[cy, cx, 1], out[cy, cx, 2] = np.nan, np.nan, np.nan
            else:
                out[cy, cx, 0], out[cy, cx, 1], out[cy, cx, 2] = r * inverse, g * inverse, b * inverse


@numba.njit(cache=True, inline="always")
def _mirror_far(index, size):  # pragma: no cover - compiled
    """reflect_101 for indices any distance outside 0..size-1 (a window wider than the image)."""
    while index < 0 or index >= size:
        index = -index if index < 0 else 2 * (size - 1) - index
    return index
