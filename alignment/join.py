"""Joining aligned stations into one model: each next station (its aligned measurements as
one cloud) is registered onto the model built so far, by the ICP stages where the platform
stood close to where it was believed, and from a global registration (FPFH features matched
by RANSAC, Open3D) where it stood centimetres off.

``join_station`` returns the correction ``T_model_station`` (4, 4) in an
:class:`~alignment.icp.AlignmentResult`, flagged when it should not be trusted.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
import open3d as o3d

from alignment import tolerances as tol
from alignment.icp import AlignmentResult, Cloud, to_open3d
from alignment.sequence import align_to, merged, moved

logger = logging.getLogger("scancell.alignment")
REGISTRATION = o3d.pipelines.registration


def _features(cloud: o3d.geometry.PointCloud) -> REGISTRATION.Feature:
    cloud.normalize_normals()
    return REGISTRATION.compute_fpfh_feature(cloud, o3d.geometry.KDTreeSearchParamHybrid(radius=tol.GLOBAL_FEATURE_RADIUS_MM,
                                                                                          max_nn=100))


def global_registration(source: Cloud, target: Cloud) -> tuple[np.ndarray, float]:
    """``T_target_source`` (4, 4) from FPFH features of both clouds thinned to
    :data:`tol.GLOBAL_VOXEL_MM`, matched by RANSAC (seeded), and the share of the source's
    thinned points it matched."""
    src, dst = to_open3d(source, tol.GLOBAL_VOXEL_MM), to_open3d(target, tol.GLOBAL_VOXEL_MM)
    o3d.utility.random.seed(0)
    distance = 1.5 * tol.GLOBAL_VOXEL_MM
    fit = REGISTRATION.registration_ransac_based_on_feature_matching(
        src, dst, _features(src), _features(dst), True, distance, REGISTRATION.TransformationEstimationPointToPoint(False), 3,
        [REGISTRATION.CorrespondenceCheckerBasedOnEdgeLength(0.9), REGISTRATION.CorrespondenceCheckerBasedOnDistance(distance)],
        REGISTRATION.RANSACConvergenceCriteria(tol.GLOBAL_ITERATIONS, 0.999))
    return np.array(fit.transformation), float(fit.fitness)


def join_station(station: Cloud, model: Cloud) -> AlignmentResult:
    """The correction ``T_model_station`` that puts ``station`` (room frame, as its own
    alignment left it) onto ``model``: the ICP stages from where the station was believed,
    and where that is not good enough, again from a global registration."""
    direct = align_to(station, [model])
    if not direct.flagged:
        return direct
    T_start, matched = global_registration(station, model)
    logger.info("station joined by global registration (%.0f %% matched): %.1f mm off", 100 * matched, np.linalg.norm(T_start[:3, 3]))
    refined = align_to(moved(station, T_start), [model])
    T = refined.T_target_source @ T_start
    return AlignmentResult(T, refined.fitness, refined.rmse_mm, refined.converged, refined.stage, refined.stages, refined.flagged)


def join_stations(stations: Sequence[Cloud]) -> tuple[AlignmentResult | None, ...]:
    """Each station after the first (the anchor) joined onto those before it; None for the
    anchor. A flagged join is recorded and not applied (docs/decisions/0015)."""
    placed, results = [stations[0]], [None]
    for station in stations[1:]:
        result = join_station(station, merged(placed))
        results.append(result)
        placed.append(station if result.flagged else moved(station, result.T_target_source))
    return tuple(results)
