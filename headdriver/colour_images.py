"""Colour frames as camera RGB of one light alone: the raw Bayer frame less the ambient frame,
interpolated at a pixel, with chromaticity pooled over Bayer cells (docs/decisions/0012).

Lightness is the pixel's own; red and blue follow the pooled window's R/G and B/G (:func:`rgb_at`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from headdriver import bayer
from headdriver.colour_images_kernels import light_alone
from headdriver.interfaces import SensorInfo

CHROMA_WINDOW_CELLS = 3
"""Default side, in 2 x 2 Bayer cells, of the window a point's chromaticity is pooled over
(3: 6 x 6 pixels, 9 red, 18 green, 9 blue values)."""


def saturated_dn(dtype: np.dtype) -> int:
    """The value a light-alone raw frame of ``dtype`` holds where the pixel saturated."""
    return int(np.iinfo(dtype).min)


class PixelRGB(NamedTuple):
    """Camera RGB (n, 3) float64 in DN of the light alone at n pixels, and (n,) bool where it
    saturated."""

    rgb: np.ndarray
    saturated: np.ndarray


@dataclass(frozen=True)
class ExposureStack:
    """One light in one camera at e exposures, each less the ambient frame of its exposure.

    The capture's ``ambient`` frame, at the same exposure with every light off, holds the dark
    offset plus what the room's own light adds, so the difference is the light's own
    contribution in DN. It is kept raw (one value a pixel).
    ``raw`` (e, h, w) int16 (int32 past 15 bits): DN of the light alone, ``saturated_dn``
    where the image or its ambient frame reached the sensor's maximum; ``chroma`` (e,
    ceil(h / 2), ceil(w / 2), 3) float32: mean R, G, B of the light alone over the window
    of Bayer cells around each cell, NaN where the window held a saturated value, or None
    (chromaticity at the pixel); ``exposures_ms`` (e,) shortest first (the reference: values
    are given in its DN); ``bayer_pattern`` of the sensor, e.g. "RGGB"; ``chroma_window_cells``
    the window's side in cells (0 without chroma).
    """

    raw: np.ndarray
    chroma: np.ndarray | None
    exposures_ms: tuple[float, ...]
    bayer_pattern: str
    chroma_window_cells: int = 0
    """Odd side of the chroma window in Bayer cells; 0 without ``chroma``."""
    cell_channels: np.ndarray = field(init=False, repr=False, compare=False)
    """(2, 2) the colour (0 R, 1 G, 2 B) at each parity of (y, x), from ``bayer_pattern``."""

    @property
    def saturated_dn(self) -> int:
        """What ``raw`` holds where a pixel saturated (the minimum of its type)."""
        return saturated_dn(self.raw.dtype)

    def __post_init__(self) -> None:
        object.__setattr__(self, "cell_channels", bayer.cell_channels(self.bayer_pattern))
        if (
            self.raw.ndim != 3
            or self.raw.dtype not in (np.int16, np.int32)
            or len(self.raw) != len(self.exposures_ms)
            or len(self.raw) == 0
        ):
            raise ValueError(
                "an exposure stack needs raw (e, h, w) int16 or int32, one per exposure; "
                f"got {self.raw.shape} {self.raw.dtype} for exposures {self.exposures_ms}"
            )
        if min(self.raw.shape[1:]) < 2:
            raise ValueError(
                "colour frames must be at least 2 x 2 pixels; "
                f"got {self.raw.shape[2]} x {self.raw.shape[1]}"
            )
        cells = (len(self.raw), -(-self.raw.shape[1] // 2), -(-self.raw.shape[2] // 2), 3)
        if (self.chroma is None) != (self.chroma_window_cells == 0) or (
            self.chroma_window_cells and self.chroma_window_cells % 2 == 0
        ):
            raise ValueError(
                "chroma_window_cells must be odd with chroma and 0 without; "
                f"got {self.chroma_window_cells}"
            )
        if self.chroma is not None and (
            self.chroma.shape != cells or self.chroma.dtype != np.float32
        ):
            raise ValueError(
                f"an exposure stack's chroma must be {cells} float32; "
                f"got {self.chroma.shape} {self.chroma.dtype}"
            )
        if list(self.exposures_ms) != sorted(set(self.exposures_ms)):
            raise ValueError(
                f"exposures must be distinct and shortest first, got {self.exposures_ms}"
            )

    def rgb_at(self, pixels: np.ndarray) -> PixelRGB:
        """Camera RGB (n, 3) float64 of the light alone at ``pixels`` (n, 2) integer (x, y),
        in DN at the reference exposure, from the longest exposure that did not saturate at
        each pixel (see :func:`rgb_at`); and (n,) bool where every exposure saturated."""
        rgb = np.zeros((len(pixels), 3))
        left = np.ones(len(pixels), dtype=bool)
        for e in range(len(self.exposures_ms) - 1, -1, -1):
            values, saturated = rgb_at(
                self.raw[e],
                None if self.chroma is None else self.chroma[e],
                self.bayer_pattern,
                pixels,
            )
            take = left & ~saturated
            rgb[take] = values[take] * (self.exposures_ms[0] / self.exposures_ms[e])
            left &= saturated
        return PixelRGB(rgb, left)


def exposure_stack(
    images: Sequence[np.ndarray],
    ambients: Sequence[np.ndarray],
    info: SensorInfo,
    exposures_ms: Sequence[float],
    chroma_window_cells: int = CHROMA_WINDOW_CELLS,
) -> ExposureStack:
    """One light's :class:`ExposureStack` from its raw frames ``images`` (e, each (h, w)
    uint16) and the ambient frames ``ambients`` of the same ``exposures_ms``; the sensor's
    ``info`` gives its Bayer pattern and bit depth. ``chroma_window_cells``: odd side of the
    chroma window in Bayer cells, 0 for none. Inputs are not modified."""
    if not len(images) == len(ambients) == len(exposures_ms) > 0:
        raise ValueError("an exposure stack needs one image and one ambient frame per exposure")
    if chroma_window_cells < 0 or (chroma_window_cells and chroma_window_cells % 2 == 0):
        raise ValueError(
            f"chroma_window_cells must be 0 (no pooling) or odd, got {chroma_window_cells}"
        )
    channels = bayer.cell_channels(info.bayer_pattern)
    h, w = np.shape(images[0])
    raw = np.empty((len(images), h, w), np.int16 if info.bit_depth <= 15 else np.int32)
    cells = (
        (-(-h // 2), -(-w // 2)) if chroma_window_cells else (0, 0)
    )  # nothing to write without a window
    chroma = np.empty((len(images), *cells, 3), np.float32)
    for e, (image, ambient) in enumerate(zip(images, ambients, strict=True)):
        if np.shape(image) != (h, w) or np.shape(ambient) != (h, w):
            raise ValueError(f"every colour and ambient frame must be {w} x {h} pixels")
        _light_alone(
            image, ambient, info.bit_depth, channels, raw[e], chroma[e], chroma_window_cells
        )
    return ExposureStack(
        raw,
        chroma if chroma_window_cells else None,
        tuple(float(e) for e in exposures_ms),
        info.bayer_pattern,
        chroma_window_cells,
    )


def _light_alone(
    image: np.ndarray,
    ambient: np.ndarray,
    bit_depth: int,
    channels: np.ndarray,
    raw: np.ndarray,
    chroma: np.ndarray,
    window_cells: int,
) -> None:
    """raw (h, w) and chroma (h2, w2, 3) of one exposure, written in place."""
    red_at, blue_at = (int(np.flatnonzero(channels.ravel() == c)[0]) for c in (0, 2))
    light_alone(
        np.ascontiguousarray(image, np.uint16),
        np.ascontiguousarray(ambient, np.uint16),
        (1 << bit_depth) - 1,
        saturated_dn(raw.dtype),
        red_at,
        blue_at,
        window_cells,
        raw,
        chroma,
    )


def pixel_rgb(raw: np.ndarray, bayer_pattern: str, pixels: np.ndarray) -> PixelRGB:
    """Bilinear demosaicing of a light-alone ``raw`` (h, w) at ``pixels`` (n, 2) integer (x,
    y): RGB (n, 3) float64 and (n,) bool where a value of the 3 x 3 neighbourhood saturated
    (edges mirrored without repeating the edge pixel).

    Each channel is the pixel's own value or the mean of its four (green) or two or four (red,
    blue) neighbours of the channel. A pixel is saturated when a raw value of its 3 x 3
    neighbourhood (what bilinear demosaicing reads) reached the sensor's maximum in the image
    or the ambient frame (``raw`` holds ``saturated_dn`` there).
    """
    x, y = pixels[:, 0].astype(np.intp), pixels[:, 1].astype(np.intp)
    steps = np.array([-1, 0, 1])
    rows, columns = (
        _reflect(y[:, None] + steps, raw.shape[0]),
        _reflect(x[:, None] + steps, raw.shape[1]),
    )
    v = raw[rows[:, :, None], columns[:, None, :]]  # (n, 3, 3)
    saturated = (v == saturated_dn(raw.dtype)).any(axis=(1, 2))
    v = v.astype(np.float64)
    orthogonal = (v[:, 0, 1] + v[:, 2, 1] + v[:, 1, 0] + v[:, 1, 2]) / 4.0
    diagonal = (v[:, 0, 0] + v[:, 0, 2] + v[:, 2, 0] + v[:, 2, 2]) / 4.0
    across, along = (v[:, 1, 0] + v[:, 1, 2]) / 2.0, (v[:, 0, 1] + v[:, 2, 1]) / 2.0
    channels = bayer.cell_channels(bayer_pattern)
    own, beside, above = (
        channels[y & 1, x & 1],
        channels[y & 1, 1 - (x & 1)],
        channels[1 - (y & 1), x & 1],
    )
    rgb = np.empty((len(x), 3))
    index = np.arange(len(x))
    green = own == 1
    rgb[index, own] = v[:, 1, 1]
    rgb[index[green], beside[green]], rgb[index[green], above[green]] = across[green], along[green]
    rgb[~green, 1] = orthogonal[~green]
    rgb[index[~green], 2 - own[~green]] = diagonal[~green]  # red's opposite is blue
    return PixelRGB(rgb, saturated)


def _reflect(index: np.ndarray, size: int) -> np.ndarray:
    return np.where(index < 0, -index, np.where(index >= size, 2 * (size - 1) - index, index))


def chroma_at(chroma: np.ndarray, pixels: np.ndarray, bayer_pattern: str) -> np.ndarray:
    """(n, 3) float64: the window means ``chroma`` (h2, w2, 3) of the Bayer cells at
    ``pixels`` (n, 2) integer (x, y), each colour's bilinear between the cells nearest the
    pixel, placed where that colour is seen in its cell (red and blue at their own pixels,
    green at the cell's centre; the edge cells repeated beyond the frame). Read from the cell
    alone, a pixel's chromaticity stepped with the 2 x 2 cell grid and its red and blue lay
    half a pixel apart: colour edges moved with the camera rather than the surface
    (docs/decisions/0027). Where a neighbouring cell is NaN (its window held a saturated
    value), the pixel's own cell's."""
    x, y = pixels[:, 0].astype(np.intp), pixels[:, 1].astype(np.intp)
    row, column = y >> 1, x >> 1
    row_beside = np.clip(row + np.where(y & 1, 1, -1), 0, chroma.shape[0] - 1)
    column_beside = np.clip(column + np.where(x & 1, 1, -1), 0, chroma.shape[1] - 1)
    own = chroma[row, column].astype(np.float64)
    along, across, corner = (
        chroma[r, c].astype(np.float64)
        for r, c in ((row, column_beside), (row_beside, column), (row_beside, column_beside))
    )
    mean = np.empty_like(own)
    channels = bayer.cell_channels(bayer_pattern)
    for colour in range(3):
        site_y, site_x = (0.5, 0.5) if colour == 1 else np.argwhere(channels == colour)[0]
        wy, wx = np.abs((y & 1) - site_y) / 2, np.abs((x & 1) - site_x) / 2
        mean[:, colour] = (1 - wy) * ((1 - wx) * own[:, colour] + wx * along[:, colour]) + wy * (
            (1 - wx) * across[:, colour] + wx * corner[:, colour]
        )
    neighbours_finite = (
        np.isfinite(along[:, 1]) & np.isfinite(across[:, 1]) & np.isfinite(corner[:, 1])
    )
    return np.where(neighbours_finite[:, None], mean, own)


def rgb_at(
    raw: np.ndarray, chroma: np.ndarray | None, bayer_pattern: str, pixels: np.ndarray
) -> PixelRGB:
    """Camera RGB (n, 3) float64 in DN of the light alone at ``pixels`` (n, 2) integer (x, y)
    of one exposure (``raw`` (h, w), ``chroma`` (h2, w2, 3) or None, as in an
    :class:`ExposureStack`), and (n,) bool where the pixel saturated.

    Green is the pixel's own; with ``chroma`` red and blue follow the window's R/G and B/G:
    lightness at the pixel, chromaticity pooled (a camera pixel's own R, G and B carry shot
    noise that scatters a* and b* by several units; docs/decisions/0010). NaN red and blue
    where the window's green is not positive; the pixel's own where the window held a
    saturated value.
    """
    rgb, saturated = pixel_rgb(raw, bayer_pattern, pixels)
    if chroma is None:
        return PixelRGB(rgb, saturated)
    mean = chroma_at(chroma, pixels, bayer_pattern)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(mean[:, 1] > 0, rgb[:, 1] / mean[:, 1], np.nan)
    pooled = np.isfinite(mean[:, 1])
    rgb[pooled, 0], rgb[pooled, 2] = (
        mean[pooled, 0] * scale[pooled],
        mean[pooled, 2] * scale[pooled],
    )
    return PixelRGB(rgb, saturated)
