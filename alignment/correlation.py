"""The plane search's rasters and their correlation (:mod:`alignment.plane_search`): points
laid on a raster of :data:`tol.SEARCH_PIXEL_MM` pixels in a plane, their slow part taken
away, and the masked normalised cross-correlation of two such rasters for every shift at once.
"""

from __future__ import annotations

import cv2
import numpy as np

from alignment import tolerances as tol


def smooth_within(values: np.ndarray, mask: np.ndarray, sigma_px: float) -> np.ndarray:
    """``values`` blurred over the pixels of ``mask`` only (normalised convolution)."""
    weight = cv2.GaussianBlur(
        mask.astype(np.float64), (0, 0), sigma_px, borderType=cv2.BORDER_CONSTANT
    )
    blurred = cv2.GaussianBlur(values * mask, (0, 0), sigma_px, borderType=cv2.BORDER_CONSTANT)
    return np.where(weight > 1e-6, blurred / np.maximum(weight, 1e-6), 0.0)


def pixel_means(
    uv: np.ndarray, values: list[np.ndarray], low: np.ndarray, shape: tuple[int, int]
) -> tuple[list[np.ndarray], np.ndarray]:
    """Per array of ``values`` (each (n,)) its mean over each pixel of :data:`tol.SEARCH_PIXEL_MM`
    of a raster of ``shape`` (rows along v, columns along u) from ``low`` (2,) mm, for points at
    ``uv`` (n, 2) mm; and the mask of pixels holding points (means are 0 elsewhere)."""
    index = np.floor((uv - low) / tol.SEARCH_PIXEL_MM).astype(np.int64)
    keep = (
        (index[:, 0] >= 0)
        & (index[:, 0] < shape[1])
        & (index[:, 1] >= 0)
        & (index[:, 1] < shape[0])
    )
    flat = index[keep, 1] * shape[1] + index[keep, 0]
    count = np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)
    means = [
        np.bincount(flat, v[keep], minlength=shape[0] * shape[1]).reshape(shape)
        / np.maximum(count, 1)
        for v in values
    ]
    return means, count > 0


def rasters(
    uvh: np.ndarray, feature: np.ndarray | None, low: np.ndarray, shape: tuple[int, int]
) -> tuple[list[np.ndarray], np.ndarray]:
    """The search's channels (:func:`pixel_means` of the relief, then of the feature if given),
    each less its slow part (a Gaussian of :data:`tol.SEARCH_HIGHPASS_MM`); and the mask."""
    means, mask = pixel_means(
        uvh[:, :2], [uvh[:, 2]] + ([] if feature is None else [feature]), low, shape
    )
    sigma_px = tol.SEARCH_HIGHPASS_MM / tol.SEARCH_PIXEL_MM
    return [np.where(mask, mean - smooth_within(mean, mask, sigma_px), 0.0) for mean in means], mask


def _correlate(a: np.ndarray, b: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """sum_x a(x) b(x + s) for every shift s, in the Fourier domain over ``shape`` (zero
    padded, wrapped shifts)."""
    return np.fft.irfft2(np.conj(np.fft.rfft2(a, shape)) * np.fft.rfft2(b, shape), shape)


def masked_ncc(
    source: np.ndarray,
    source_mask: np.ndarray,
    target: np.ndarray,
    target_mask: np.ndarray,
    max_shift_px: int,
) -> tuple[np.ndarray, np.ndarray]:
    """The normalised cross-correlation of ``source`` and ``target`` (same shape) over the
    pixels both masks cover, for every shift (dy, dx) of the source within ``max_shift_px``:
    (ncc (2m + 1, 2m + 1), overlap pixel counts of the same shape); index [m + dy, m + dx].
    For every shift at once, in the Fourier domain, after Padfield 2012, "Masked object
    registration in the Fourier domain", IEEE Trans. Image Processing 21(5)."""
    size = (source.shape[0] + max_shift_px + 1, source.shape[1] + max_shift_px + 1)
    ms, mt = source_mask.astype(np.float64), target_mask.astype(np.float64)
    s, t = source * ms, target * mt
    n = _correlate(ms, mt, size)
    sum_s, sum_t = _correlate(s, mt, size), _correlate(ms, t, size)
    sum_ss, sum_tt, sum_st = (
        _correlate(s * s, mt, size),
        _correlate(ms, t * t, size),
        _correlate(s, t, size),
    )
    rows = np.r_[size[0] - max_shift_px : size[0], 0 : max_shift_px + 1]
    cols = np.r_[size[1] - max_shift_px : size[1], 0 : max_shift_px + 1]
    pick = np.ix_(rows, cols)
    n, sum_s, sum_t, sum_ss, sum_tt, sum_st = (
        x[pick] for x in (n, sum_s, sum_t, sum_ss, sum_tt, sum_st)
    )
    n = np.round(n)
    safe = np.maximum(n, 1.0)
    variance = np.maximum(sum_ss - sum_s**2 / safe, 0.0) * np.maximum(sum_tt - sum_t**2 / safe, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ncc = np.where(
            (n > 0) & (variance > 0), (sum_st - sum_s * sum_t / safe) / np.sqrt(variance), 0.0
        )
    return ncc, n
