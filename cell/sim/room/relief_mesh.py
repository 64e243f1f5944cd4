"""An adaptive, crack-free triangle mesh of a height raster (:func:`adaptive_mesh`): flat
panels get few triangles and steep carving gets many.
"""

from __future__ import annotations

import numpy as np

BLOCK = 16
STRIDES = (1, 2, 4, 8, 16)


def _linear_error(height: np.ndarray, stride: int) -> np.ndarray:
    """|piecewise-bilinear interpolation at ``stride`` - height|, per raster node (h, w)."""
    rows, cols = height.shape
    coarse = height[::stride, ::stride]
    y = np.minimum(np.arange(rows) / stride, coarse.shape[0] - 1 - 1e-9)
    x = np.minimum(np.arange(cols) / stride, coarse.shape[1] - 1 - 1e-9)
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = (y - y0)[:, None], (x - x0)[None, :]
    y1, x1 = np.minimum(y0 + 1, coarse.shape[0] - 1), np.minimum(x0 + 1, coarse.shape[1] - 1)
    top = coarse[y0][:, x0] * (1 - fx) + coarse[y0][:, x1] * fx
    bottom = coarse[y1][:, x0] * (1 - fx) + coarse[y1][:, x1] * fx
    return np.abs(top * (1 - fy) + bottom * fy - height)


def block_strides(height: np.ndarray, tolerance_mm: float) -> np.ndarray:
    """Stride (by, bx) int of each block: the largest that keeps within the tolerance."""
    rows, cols = (height.shape[0] - 1) // BLOCK, (height.shape[1] - 1) // BLOCK
    chosen = np.ones((rows, cols), dtype=int)
    for stride in STRIDES[1:]:
        error = _linear_error(height, stride)[: rows * BLOCK + 1, : cols * BLOCK + 1]
        worst = np.maximum.reduceat(
            np.maximum.reduceat(error, np.arange(0, rows * BLOCK, BLOCK), axis=0),
            np.arange(0, cols * BLOCK, BLOCK),
            axis=1,
        )[:rows, :cols]
        chosen = np.where(worst <= tolerance_mm, stride, chosen)
    return chosen


def _block_nodes(strides: np.ndarray, stride: int, width: int) -> np.ndarray:
    """Raster node ids (blocks, n, n) of every block of ``stride``, n = BLOCK / stride + 1."""
    by, bx = np.nonzero(strides == stride)
    offsets = np.arange(0, BLOCK + 1, stride)
    local = offsets[:, None] * width + offsets[None, :]
    return (by * BLOCK * width + bx * BLOCK)[:, None, None] + local[None]


def _edge_lines(strides: np.ndarray, stride: int, width: int) -> np.ndarray:
    """Node ids (blocks * 4, BLOCK + 1) along the four edges of every block of ``stride``."""
    by, bx = np.nonzero(strides == stride)
    steps = np.arange(BLOCK + 1)
    base = (by * BLOCK * width + bx * BLOCK)[:, None]
    lines = [
        base + steps,
        base + BLOCK * width + steps,
        base + steps * width,
        base + BLOCK + steps * width,
    ]
    return np.concatenate(lines)


def _snap_edges(height: np.ndarray, strides: np.ndarray) -> np.ndarray:
    """Heights with every block's border nodes on the straight edges of its coarser neighbours."""
    flat, snapped = height.ravel(), height.ravel().copy()
    position = np.arange(BLOCK + 1)
    for stride in STRIDES[1:]:
        lines = _edge_lines(strides, stride, height.shape[1])
        if lines.size == 0:
            continue
        low = (position // stride) * stride
        high = np.minimum(low + stride, BLOCK)
        weight = (position - low) / stride
        snapped[lines] = flat[lines[:, low]] * (1 - weight) + flat[lines[:, high]] * weight
    return snapped.reshape(height.shape)


def adaptive_mesh(
    u: np.ndarray, v: np.ndarray, height: np.ndarray, *, tolerance_mm: float
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (m, 3) (u, v, h) and faces (k, 3) uint32 for ``height`` (len(v), len(u)).

    The raster is cut into blocks of BLOCK cells; each block is triangulated with the largest
    stride (1, 2, 4, ... BLOCK) whose piecewise-linear surface stays within ``tolerance_mm``
    of the raster in that block. Where a finer block meets a coarser one, the finer block's
    border vertices are moved onto the coarser block's edge, so the mesh has no cracks.
    The raster is cropped to whole blocks (the caller pads it to cover what it needs).
    """
    strides = block_strides(height, tolerance_mm)
    snapped = _snap_edges(height, strides)
    faces = []
    for stride in STRIDES:
        grid = _block_nodes(strides, stride, height.shape[1])
        if grid.size == 0:
            continue
        a, b, c, d = grid[:, :-1, :-1], grid[:, :-1, 1:], grid[:, 1:, :-1], grid[:, 1:, 1:]
        faces.append(np.stack([a.ravel(), b.ravel(), d.ravel()], axis=1))
        faces.append(np.stack([a.ravel(), d.ravel(), c.ravel()], axis=1))
    faces = np.concatenate(faces)
    used = np.unique(faces)
    remap = np.zeros(height.size, dtype=np.uint32)
    remap[used] = np.arange(len(used), dtype=np.uint32)
    uu, vv = np.meshgrid(u, v)
    vertices = np.stack([uu.ravel()[used], vv.ravel()[used], snapped.ravel()[used]], axis=1)
    return vertices, remap[faces]
