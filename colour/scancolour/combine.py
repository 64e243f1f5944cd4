"""One CIELab per point from the images of several lights: lightness the median after
dropping the brightest and the darkest image, a* and b* from the images that ranking kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AB_STATISTICS = ("median", "mean")


@dataclass(frozen=True)
class CombinedLab:
    """Per point (n,): ``lab`` (n, 3) CIELab (NaN where no image was usable), ``images``
    how many images were usable and ``used`` (n, k) bool, the images the value came from."""

    lab: np.ndarray
    images: np.ndarray
    used: np.ndarray


def kept_by_lightness(lightness: np.ndarray, usable: np.ndarray) -> np.ndarray:
    """(n, k) bool: the usable images of each point but its brightest and darkest, where it
    has at least three. lightness: (n, k); usable: (n, k) bool."""
    ranked = np.where(usable, lightness, np.inf)
    rank = np.argsort(np.argsort(ranked, axis=1, kind="stable"), axis=1, kind="stable")
    count = usable.sum(axis=1, keepdims=True)
    rejecting = count >= 3
    inner = (rank >= 1) & (rank <= count - 2)
    return usable & np.where(rejecting, inner, True)


def combine_lab(
    lab: np.ndarray, usable: np.ndarray, *, ab_statistic: str = "median"
) -> CombinedLab:
    """Combine per-image CIELab into one per point.

    lab: (n, k, 3) CIELab of each point in each of k images; usable: (n, k) bool, False
    for images dropped before (barely lit, saturated, no model). ``ab_statistic``: how the
    kept images' a* and b* are combined, "median" or "mean". Inputs are not modified.

    Each light gives its own CIELab of a point (its camera-light model applied to the image
    corrected for the light the point received). A specular highlight makes one image too
    bright, a shadow one too dark, so lightness is the median after dropping the brightest
    and the darkest image; a* and b* come from the images kept by that lightness ranking (a
    highlight carries the light's colour, a shadow the ambient's). With fewer than three
    usable images nothing can be rejected and all of them are used.
    """
    if ab_statistic not in AB_STATISTICS:
        raise ValueError(f"ab_statistic must be one of {AB_STATISTICS}, not {ab_statistic!r}")
    lab, usable = np.asarray(lab, dtype=np.float64), np.asarray(usable, dtype=bool)
    if lab.ndim != 3 or lab.shape[2] != 3 or usable.shape != lab.shape[:2]:
        raise ValueError(
            f"lab must be (n, k, 3) and usable (n, k); got {lab.shape} and {usable.shape}"
        )
    usable = usable & np.isfinite(lab).all(axis=2)
    used = kept_by_lightness(lab[..., 0], usable)
    chosen = np.where(used[..., None], lab, np.nan)
    out = np.full((len(lab), 3), np.nan)
    some = used.any(axis=1)
    out[some, 0] = np.nanmedian(chosen[some, :, 0], axis=1)
    reduce = np.nanmedian if ab_statistic == "median" else np.nanmean
    out[some, 1:] = reduce(chosen[some, :, 1:], axis=1)
    return CombinedLab(out, usable.sum(axis=1), used)
