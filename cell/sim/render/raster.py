"""Fast sampling of float32 rasters at scattered points (bicubic or bilinear, via cv2.remap,
which quantises positions to 1/32 of a raster cell).
"""

from __future__ import annotations

import cv2
import numpy as np

_ROW = 2048


def sample(raster: np.ndarray, x: np.ndarray, y: np.ndarray, *, cubic: bool = True) -> np.ndarray:
    """Values (n,) float32 of ``raster`` (h, w) float32 at pixel coordinates x, y (n,).

    cv2.remap quantises positions to 1/32 of a raster cell; with 0.2-0.4 mm cells that is
    6-12 um along the surface, which moves a rendered point by at most a few micrometres off
    the exact surface (and by much less on the flat areas that dominate).
    """
    n = x.size
    rows = max(1, -(-n // _ROW))
    map_x = np.zeros(rows * _ROW, dtype=np.float32)
    map_y = np.zeros(rows * _ROW, dtype=np.float32)
    map_x[:n], map_y[:n] = x, y
    shape = (rows, _ROW)
    flag = cv2.INTER_CUBIC if cubic else cv2.INTER_LINEAR
    out = cv2.remap(
        raster, map_x.reshape(shape), map_y.reshape(shape), flag, borderMode=cv2.BORDER_REPLICATE
    )
    return out.reshape(-1)[:n]
