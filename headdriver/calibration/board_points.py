"""Calibration board observations: ChArUco corners in a camera image, and the projector
coordinates of the same corners from the decoded fringe maps (local homographies)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from headdriver.bayer import demosaic_code

MIN_SAMPLES = 12


@dataclass(frozen=True)
class CornerSet:
    """Board corner ``ids`` (k,) int and their image points ``points`` (k, 2) float64 px."""

    ids: np.ndarray
    points: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)


def grey_image(raw: np.ndarray, *, bayer_pattern: str, black_level: float) -> np.ndarray:
    """8-bit grey image (h, w) of a raw Bayer frame, scaled so its 99.5th percentile is 240."""
    bgr_code = demosaic_code(bayer_pattern)
    grey_code = {
        cv2.COLOR_BayerBG2BGR: cv2.COLOR_BayerBG2GRAY,
        cv2.COLOR_BayerRG2BGR: cv2.COLOR_BayerRG2GRAY,
        cv2.COLOR_BayerGB2BGR: cv2.COLOR_BayerGB2GRAY,
        cv2.COLOR_BayerGR2BGR: cv2.COLOR_BayerGR2GRAY,
    }[bgr_code]
    signal = np.maximum(raw.astype(np.float32) - black_level, 0)
    top = max(float(np.percentile(signal, 99.5)), 1.0)
    mosaic = np.clip(signal * (240.0 / top), 0, 255).astype(np.uint8)
    return cv2.cvtColor(mosaic, grey_code)


def detect_corners(grey: np.ndarray, board: cv2.aruco.CharucoBoard) -> CornerSet:
    """ChArUco corners found in ``grey`` (sub-pixel; OpenCV >= 4.14 for unbiased corners)."""
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(grey)
    if ids is None or len(ids) == 0:
        return CornerSet(np.zeros(0, dtype=int), np.zeros((0, 2)))
    return CornerSet(ids.ravel().astype(int), corners.reshape(-1, 2).astype(np.float64))


def projector_corners(
    corners: CornerSet, position_x: np.ndarray, position_y: np.ndarray, *, radius_px: int
) -> CornerSet:
    """Projector coordinates of ``corners`` from decoded column and row maps (h, w) px.

    Around each corner the decoded pixels within ``radius_px`` define a local homography
    from camera to projector (the board is flat), evaluated at the corner's sub-pixel
    position; corners with fewer than MIN_SAMPLES decoded neighbours are dropped."""
    h, w = position_x.shape
    ids, points = [], []
    for corner_id, (cx, cy) in zip(corners.ids, corners.points, strict=True):
        x0, x1 = max(int(cx) - radius_px, 0), min(int(cx) + radius_px + 1, w)
        y0, y1 = max(int(cy) - radius_px, 0), min(int(cy) + radius_px + 1, h)
        u, v = position_x[y0:y1, x0:x1], position_y[y0:y1, x0:x1]
        ok = np.isfinite(u) & np.isfinite(v)
        if ok.sum() < MIN_SAMPLES:
            continue
        yy, xx = np.nonzero(ok)
        src = np.stack([xx + x0, yy + y0], axis=1).astype(np.float64)
        dst = np.stack([u[ok], v[ok]], axis=1).astype(np.float64)
        H, _ = cv2.findHomography(src - (cx, cy), dst, 0)
        if H is None:
            continue
        mapped = cv2.perspectiveTransform(np.zeros((1, 1, 2)), H)[0, 0]
        ids.append(corner_id)
        points.append(mapped)
    return CornerSet(np.array(ids, dtype=int), np.array(points).reshape(-1, 2))


@dataclass(frozen=True)
class DenseSamples:
    """Decoded board pixels: camera ``pixels`` (m, 2) and their projector ``projector`` (m, 2)."""

    pixels: np.ndarray
    projector: np.ndarray

    def __len__(self) -> int:
        return len(self.pixels)


def dense_samples(
    corners: CornerSet,
    position_x: np.ndarray,
    position_y: np.ndarray,
    *,
    count: int,
    rng: np.random.Generator,
) -> DenseSamples:
    """Up to ``count`` decoded pixels inside the hull of the detected corners (so on the
    board), drawn at random."""
    empty = DenseSamples(np.zeros((0, 2)), np.zeros((0, 2)))
    if len(corners) < 4:
        return empty
    hull = cv2.convexHull(corners.points.astype(np.float32))
    mask = np.zeros(position_x.shape, dtype=np.uint8)
    cv2.fillConvexPoly(mask, np.round(hull).astype(np.int32), 1)
    ok = (mask > 0) & np.isfinite(position_x) & np.isfinite(position_y)
    ys, xs = np.nonzero(ok)
    if len(ys) == 0:
        return empty
    pick = rng.choice(len(ys), size=min(count, len(ys)), replace=False)
    pixels = np.stack([xs[pick], ys[pick]], axis=1).astype(np.float64)
    projector = np.stack(
        [position_x[ys[pick], xs[pick]], position_y[ys[pick], xs[pick]]], axis=1
    ).astype(np.float64)
    return DenseSamples(pixels, projector)
