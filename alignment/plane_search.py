"""Finding where a station stands along the surface when its platform stood centimetres off
where the operator entered it (:mod:`alignment.join`): a search over the shifts and turns a
platform can make, flagged where its best place is not distinct (docs/decisions/0020).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud, bounds
from alignment.correlation import masked_ncc, pixel_means, rasters
from alignment.sequence import moved

logger = logging.getLogger("scancell.alignment")


@dataclass(frozen=True)
class PlaneFrame:
    """The overlap's plane: ``centre`` (3,) mm and ``axes`` (3, 3), rows u, v (in the plane)
    and n (its normal)."""

    centre: np.ndarray
    axes: np.ndarray


@dataclass(frozen=True)
class SearchResult:
    """The search's best place ``T_target_source`` (4, 4) with its ``score`` (the mean
    correlation over the channels, up to 1), the best score of another peak (``runner_up``:
    :func:`_runner_up`), and why it should not be trusted ("" if it can)."""

    T_target_source: np.ndarray
    score: float
    runner_up: float
    flagged: str


def plane_frame(points: np.ndarray) -> PlaneFrame:
    """The least-squares plane of ``points`` (n, 3) mm."""
    centre = points.mean(axis=0)
    _, _, axes = np.linalg.svd(
        points[
            np.random.default_rng(0).choice(len(points), min(len(points), 50_000), replace=False)
        ]
        - centre,
        full_matrices=False,
    )
    return PlaneFrame(centre, axes)


def _plane_coordinates(cloud: Cloud, frame: PlaneFrame, turn_deg: float) -> np.ndarray:
    """(n, 3): u, v, height of ``cloud``'s points in ``frame``, turned by ``turn_deg`` about its
    normal through its centre."""
    local = (cloud.points - frame.centre) @ frame.axes.T
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    return np.column_stack(
        [c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1], local[:, 2]]
    )


def _peak_offset(scores: np.ndarray, row: int | np.integer, col: int | np.integer) -> np.ndarray:
    """Sub-pixel (dx, dy) of the peak at [row, col] of ``scores``, by a parabola through it and
    its neighbours along each axis."""
    offsets = []
    for a, b, c in (scores[row, col - 1 : col + 2], scores[row - 1 : row + 2, col]):
        curvature = a - 2 * b + c
        offsets.append(
            float(np.clip(0.5 * (a - c) / curvature, -0.5, 0.5)) if curvature < 0 else 0.0
        )
    return np.array(offsets)


def _runner_up(scores: np.ndarray, row: int | np.integer, col: int | np.integer) -> float:
    """The best score (2D, over shifts) of a peak other than the one at [row, col]: a local
    maximum within :data:`tol.SEARCH_DISTINCT_MM` around it, and at least as far from the best."""
    reach = int(np.ceil(tol.SEARCH_DISTINCT_MM / tol.SEARCH_PIXEL_MM))
    scores = scores.astype(np.float32)
    peaks = scores >= cv2.dilate(scores, np.ones((2 * reach + 1, 2 * reach + 1), np.uint8))
    rows, cols = np.indices(scores.shape)
    peaks &= np.hypot(rows - row, cols - col) > reach
    return float(scores[peaks].max(initial=-1.0))


def _transform(frame: PlaneFrame, turn_deg: float, shift_uv: np.ndarray) -> np.ndarray:
    """``T_target_source`` (4, 4): a turn of ``turn_deg`` about the plane's normal through its
    centre, then ``shift_uv`` (2,) mm along its axes."""
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    local = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = frame.axes.T @ local @ frame.axes
    T[:3, 3] = frame.centre + frame.axes.T @ np.array([*shift_uv, 0.0]) - T[:3, :3] @ frame.centre
    return T


def _turn_scores(
    source: Cloud,
    target_rasters: tuple[list[np.ndarray], np.ndarray],
    frame: PlaneFrame,
    low: np.ndarray,
    turn_deg: float,
    use_feature: bool,
) -> np.ndarray:
    """The mean correlation over the channels for every shift at one turn (-1 where the two
    cover under half the pixels they cover at best)."""
    target_channels, target_mask = target_rasters
    channels, mask = rasters(
        _plane_coordinates(source, frame, turn_deg),
        source.feature if use_feature else None,
        low,
        target_mask.shape,
    )
    shift_px = int(np.ceil(tol.SEARCH_MAX_SHIFT_MM / tol.SEARCH_PIXEL_MM))
    results = [
        masked_ncc(s, mask, t, target_mask, shift_px)
        for s, t in zip(channels, target_channels, strict=True)
    ]
    overlap = results[0][1]
    return np.where(
        overlap >= 0.5 * overlap.max(), np.mean([ncc for ncc, _ in results], axis=0), -1.0
    )


def search_in_plane(source: Cloud, target: Cloud) -> SearchResult:
    """Where ``source`` (points near ``target``'s, as believed) lies on ``target``: the best
    turn and shift in the target's plane, as ``T_target_source`` (4, 4).

    A wall or ceiling section is close to a plane, and the platform's error is a shift along
    the floor and a turn about the vertical: for the overlap between two stations that is a
    shift within the overlap's plane, a small turn about its normal (a ceiling) or a small
    tilt out of it (a wall), and an offset along the normal. The search tries every shift on
    a raster of :data:`tol.SEARCH_PIXEL_MM` pixels up to :data:`tol.SEARCH_MAX_SHIFT_MM`, at
    each turn of :data:`tol.SEARCH_TURNS_DEG`, and scores each by the normalised
    cross-correlation of the two clouds' relief (the height above the plane, its slow part
    taken away: tilts and offsets drop out) and, where both carry it, of their texture
    feature, over the pixels both cover (:func:`alignment.correlation.masked_ncc`). Unlike
    matched point features it cannot pick a turn the platform cannot make, and it says how
    distinct its best place is: decoration that repeats along the wall scores alike at each
    repeat, and such a search is flagged rather than trusted."""
    frame = plane_frame(target.points)
    use_feature = source.feature is not None and target.feature is not None
    target_uvh = _plane_coordinates(target, frame, 0.0)
    low, high = bounds(
        np.concatenate([_plane_coordinates(source, frame, 0.0)[:, :2], target_uvh[:, :2]])
    )
    low = low - tol.SEARCH_MAX_SHIFT_MM
    shape = cast(
        "tuple[int, int]",
        tuple(
            int(x)
            for x in np.ceil((high + tol.SEARCH_MAX_SHIFT_MM - low) / tol.SEARCH_PIXEL_MM)[::-1] + 1
        ),
    )  # (rows, columns): the plane is two-dimensional
    target_rasters = rasters(target_uvh, target.feature if use_feature else None, low, shape)
    scores = np.stack(
        [
            _turn_scores(source, target_rasters, frame, low, turn, use_feature)
            for turn in tol.SEARCH_TURNS_DEG
        ]
    )
    turn, row, col = np.unravel_index(int(np.argmax(scores)), scores.shape)
    centre = (np.array(scores.shape[1:]) - 1) // 2
    best, runner_up = float(scores[turn, row, col]), _runner_up(scores.max(axis=0), row, col)
    inner = 0 < row < scores.shape[1] - 1 and 0 < col < scores.shape[2] - 1
    shift_px = np.array([col - centre[1], row - centre[0]], dtype=float) + (
        _peak_offset(scores[turn], row, col) if inner else 0.0
    )
    T = _transform(frame, float(tol.SEARCH_TURNS_DEG[turn]), tol.SEARCH_PIXEL_MM * shift_px)
    T[:3, 3] += frame.axes[2] * _height_offset_mm(
        _plane_coordinates(moved(source, T), frame, 0.0), target_uvh, low, shape
    )
    logger.info(
        "plane search: best %.2f at %.1f mm, %.1f deg; next best %.2f",
        best,
        float(np.linalg.norm(shift_px)) * tol.SEARCH_PIXEL_MM,
        tol.SEARCH_TURNS_DEG[turn],
        runner_up,
    )
    return SearchResult(T, best, runner_up, _search_flag(best, runner_up))


def _height_offset_mm(
    source_uvh: np.ndarray, target_uvh: np.ndarray, low: np.ndarray, shape: tuple[int, int]
) -> float:
    """The median height (mm, along the plane's normal) of the target above the source over
    the pixels both cover (each (n, 3): u, v, height in the plane's frame)."""
    (source_height,), source_mask = pixel_means(source_uvh[:, :2], [source_uvh[:, 2]], low, shape)
    (target_height,), target_mask = pixel_means(target_uvh[:, :2], [target_uvh[:, 2]], low, shape)
    both = source_mask & target_mask
    return float(np.median(target_height[both] - source_height[both])) if both.any() else 0.0


def _search_flag(best: float, runner_up: float) -> str:
    if best < tol.SEARCH_MIN_SCORE:
        return (
            f"no place along the surface fits (best correlation {best:.2f}, "
            f"at least {tol.SEARCH_MIN_SCORE} needed)"
        )
    if runner_up > tol.SEARCH_MAX_RUNNER_UP * best:
        return (
            f"two places along the surface fit alike (correlation {best:.2f} and {runner_up:.2f}): "
            "the decoration repeats; place the station by hand"
        )
    return ""
