"""Fitting the VDI/VDE 2634-2 artefacts in a scan: spheres and planes, found by RANSAC and
fitted by least squares. Points (n, 3), mm, any frame.

VDI/VDE 2634 part 2 allows leaving out up to 0.3 % of the points as outliers for the form
figures; :func:`trimmed_range` does exactly that and no more.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

OUTLIER_SHARE = 0.003
"""The share of points VDI/VDE 2634-2 allows leaving out as outliers for the form figures."""
RANSAC_SAMPLE = 50_000
"""Points the RANSAC searches score candidates on; the winner is refit on all its inliers."""
MIN_TRIALS = 50
INLIER_TOLERANCE_MM = 0.3
"""Distance from a candidate surface within which a point counts as on it."""


@dataclass(frozen=True)
class SphereFit:
    """Centre (3,), radius (mm), signed radial residuals (m,) of the ``points`` (m, 3) used."""

    centre: np.ndarray
    radius: float
    residuals: np.ndarray
    points: np.ndarray


@dataclass(frozen=True)
class PlaneFit:
    """A point on the plane (3,), unit normal (3,), residuals (m,) of the ``points`` used."""

    point: np.ndarray
    normal: np.ndarray
    residuals: np.ndarray
    points: np.ndarray


def trimmed(residuals: np.ndarray, share: float = OUTLIER_SHARE) -> np.ndarray:
    """The residuals without the ``share`` of largest |residuals|."""
    keep = np.sort(np.abs(residuals))[int(np.ceil(len(residuals) * (1 - share))) - 1]
    return residuals[np.abs(residuals) <= keep]


def trimmed_range(residuals: np.ndarray, share: float = OUTLIER_SHARE) -> float:
    """max - min of the residuals once the ``share`` of largest |residuals| is left out."""
    kept = trimmed(residuals, share)
    return float(kept.max() - kept.min())


def _ransac_trials(inlier_share: float, sample_size: int, confidence: float = 0.9999) -> int:
    """Trials after which an all-inlier sample has been drawn with ``confidence`` (at least 50)."""
    miss = 1.0 - inlier_share**sample_size
    if miss <= 0.0:
        return MIN_TRIALS
    return max(MIN_TRIALS, int(np.ceil(np.log(1.0 - confidence) / np.log(miss))))


def fit_sphere(points: np.ndarray) -> SphereFit:
    """Least-squares sphere (free radius): algebraic start, then geometric refinement."""
    points = np.asarray(points, dtype=np.float64)
    A = np.concatenate([2 * points, np.ones((len(points), 1))], axis=1)
    b = (points**2).sum(axis=1)
    solution = np.linalg.lstsq(A, b, rcond=None)[0]
    centre = solution[:3]
    radius = float(np.sqrt(solution[3] + centre @ centre))

    def residuals(x: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points - x[:3], axis=1) - x[3]

    refined = least_squares(residuals, np.append(centre, radius), method="lm").x
    return SphereFit(refined[:3], float(refined[3]), residuals(refined), points)


def fit_plane(points: np.ndarray) -> PlaneFit:
    """Least-squares plane (total least squares through the centroid)."""
    points = np.asarray(points, dtype=np.float64)
    centroid = points.mean(axis=0)
    normal = np.linalg.svd(points - centroid, full_matrices=False)[2][2]
    return PlaneFit(centroid, normal, (points - centroid) @ normal, points)


def find_spheres(
    points: np.ndarray,
    radius_mm: float,
    *,
    count: int,
    tolerance_mm: float = INLIER_TOLERANCE_MM,
    seed: int = 0,
    iterations: int = 2000,
) -> list[SphereFit]:
    """The ``count`` spheres of about ``radius_mm`` with most points within ``tolerance_mm``:
    RANSAC on 4-point spheres whose points lie within a diameter of each other, each winner
    refit by least squares on its inliers."""
    rng = np.random.default_rng(seed)
    remaining = np.asarray(points, dtype=np.float64)
    found = []
    for _ in range(count):
        sample = remaining[
            rng.choice(len(remaining), min(len(remaining), RANSAC_SAMPLE), replace=False)
        ]
        tree = cKDTree(sample)
        best, best_count, needed = None, 0, iterations
        for trial in range(iterations):
            near = tree.query_ball_point(sample[rng.integers(len(sample))], 2 * radius_mm)
            if len(near) < 4:
                continue
            candidate = _sphere_through(sample[rng.choice(near, 4, replace=False)])
            if candidate is None or abs(candidate[1] - radius_mm) > 2 * tolerance_mm:
                continue
            inliers = int(
                (
                    np.abs(np.linalg.norm(sample - candidate[0], axis=1) - radius_mm) < tolerance_mm
                ).sum()
            )
            if inliers > best_count:
                best, best_count = candidate[0], inliers
                needed = _ransac_trials(best_count / len(sample), 4)
            if best is not None and trial >= needed:
                break
        if best is None or best_count < 50 * len(sample) / len(remaining):
            raise ValueError(f"no sphere of radius {radius_mm} mm found in {len(remaining)} points")
        on_sphere = np.abs(np.linalg.norm(remaining - best, axis=1) - radius_mm) < tolerance_mm
        found.append(fit_sphere(remaining[on_sphere]))
        remaining = remaining[~on_sphere]
    return found


def _sphere_through(four: np.ndarray) -> tuple[np.ndarray, float] | None:
    A = np.concatenate([2 * four, np.ones((4, 1))], axis=1)
    try:
        solution = np.linalg.solve(A, (four**2).sum(axis=1))
    except np.linalg.LinAlgError:
        return None
    value = solution[3] + solution[:3] @ solution[:3]
    return (solution[:3], float(np.sqrt(value))) if value > 0 else None


def find_plane(
    points: np.ndarray,
    *,
    tolerance_mm: float = INLIER_TOLERANCE_MM,
    seed: int = 0,
    iterations: int = 500,
) -> PlaneFit:
    """The plane with most points within ``tolerance_mm`` (RANSAC), refit on its inliers."""
    rng = np.random.default_rng(seed)
    points = np.asarray(points, dtype=np.float64)
    sample = points[rng.choice(len(points), min(len(points), RANSAC_SAMPLE), replace=False)]
    best, best_count, needed = None, 0, iterations
    for trial in range(iterations):
        a, b, c = sample[rng.choice(len(sample), 3, replace=False)]
        normal = np.cross(b - a, c - a)
        if np.linalg.norm(normal) < 1e-9:
            continue
        normal /= np.linalg.norm(normal)
        inliers = int((np.abs((sample - a) @ normal) < tolerance_mm).sum())
        if inliers > best_count:
            best, best_count = (a, normal), inliers
            needed = _ransac_trials(best_count / len(sample), 3)
        if trial >= needed:
            break
    if best is None:
        raise ValueError(f"no plane found in {len(points)} points")
    return fit_plane(points[np.abs((points - best[0]) @ best[1]) < tolerance_mm])
