"""Aligning one measurement to what is already aligned: the ICP stages (Open3D, legacy
point-to-plane) and the data layer's texture stage (:mod:`alignment.texture_fit`); millimetres
throughout, every tolerance in :mod:`alignment.tolerances`. A result that does not deserve
trust is flagged, never silently used.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import cast

import numpy as np
import open3d as o3d

from alignment import tolerances as tol
from alignment.cloud import Cloud, thinned, to_open3d
from alignment.constraint import constraint_of, held_information, held_to_geometry
from alignment.results import AlignmentResult, StageResult
from alignment.texture_fit import fit_texture

logger = logging.getLogger("scancell.alignment")
REGISTRATION = o3d.pipelines.registration


def search_radius_mm(distance_mm: float, source: Cloud, target: Cloud) -> float:
    """``distance_mm``, widened to :data:`tol.SPACINGS_PER_RADIUS` point spacings of the sparser
    cloud."""
    return max(
        distance_mm,
        tol.SPACINGS_PER_RADIUS * max(source.spacing_mm or 0.0, target.spacing_mm or 0.0),
    )


def _criteria(iterations: int = tol.ITERATIONS) -> REGISTRATION.ICPConvergenceCriteria:
    return REGISTRATION.ICPConvergenceCriteria(
        relative_fitness=tol.RELATIVE_FITNESS,
        relative_rmse=tol.RELATIVE_RMSE,
        max_iteration=iterations,
    )


class ThinnedPair:
    """A source and a target as Open3D clouds, thinned once per voxel size and reused by
    every stage that asks for that size (the source also cut to :data:`tol.SOURCE_POINTS`).
    ``levels``: (source, target) already thinned to a voxel size (mm), used as they are for
    that size (:mod:`alignment.levels`)."""

    def __init__(
        self,
        source: Cloud,
        target: Cloud,
        levels: Mapping[float, tuple[Cloud, Cloud]] | None = None,
    ) -> None:
        self.levels: dict[float | None, tuple[Cloud, Cloud]]
        self.source, self.target, self.levels = (
            source,
            target,
            dict(cast("Mapping[float | None, tuple[Cloud, Cloud]]", levels or {})),
        )  # keyed by voxel size; None (every point) is never a level, only looked up
        self._made: dict[float | None, tuple[o3d.geometry.PointCloud, o3d.geometry.PointCloud]] = {}

    def at(self, voxel_mm: float | None) -> tuple[o3d.geometry.PointCloud, o3d.geometry.PointCloud]:
        if voxel_mm not in self._made:
            source, target, thin = (
                *self.levels.get(voxel_mm, (self.source, self.target)),
                voxel_mm not in self.levels,
            )
            self._made[voxel_mm] = (
                to_open3d(source, voxel_mm if thin else None, tol.SOURCE_POINTS),
                to_open3d(target, voxel_mm if thin else None),
            )
        return self._made[voxel_mm]

    def clouds_at(self, voxel_mm: float) -> tuple[Cloud, Cloud]:
        """(source, target) as :class:`Cloud` thinned to ``voxel_mm`` (:func:`thinned`), or the
        given level of that size."""
        if voxel_mm not in self.levels:
            self.levels[voxel_mm] = (thinned(self.source, voxel_mm), thinned(self.target, voxel_mm))
        return self.levels[voxel_mm]


def _estimation(robust_mm: float | None) -> REGISTRATION.TransformationEstimationPointToPlane:
    """Point-to-plane, each match weighed by Tukey's biweight of its residual (zero beyond
    ``robust_mm``) where ``robust_mm`` is given."""
    if robust_mm is None:
        return REGISTRATION.TransformationEstimationPointToPlane()
    return REGISTRATION.TransformationEstimationPointToPlane(REGISTRATION.TukeyLoss(k=robust_mm))


def run_stage(
    name: str,
    pair: ThinnedPair,
    T: np.ndarray,
    voxel_mm: float | None,
    distance_mm: float,
    robust_mm: float | None = None,
    iterations: int = tol.ITERATIONS,
) -> StageResult:
    """One ICP stage of ``pair`` from the correction ``T``: point-to-plane, held to what the
    overlap's geometry constrains (:func:`alignment.constraint.held_to_geometry`);
    ``distance_mm`` is widened to the points' spacing; ``robust_mm``: Tukey's biweight of the
    matches' residuals (None: every match counts in full); at most ``iterations`` steps."""
    src, dst = pair.at(voxel_mm)
    distance = search_radius_mm(distance_mm, pair.source, pair.target)
    fit = REGISTRATION.registration_icp(
        src, dst, distance, T, _estimation(robust_mm), _criteria(iterations)
    )
    matches = np.asarray(fit.correspondence_set)
    if len(matches) < 10:
        return StageResult(name, float(fit.fitness), float("inf"), np.array(T, dtype=float))
    T_result = np.array(fit.transformation)
    points = np.asarray(src.points)[matches[:, 0]] @ T_result[:3, :3].T + T_result[:3, 3]
    target_points, target_normals = (
        np.asarray(dst.points)[matches[:, 1]],
        np.asarray(dst.normals)[matches[:, 1]],
    )
    constraint = constraint_of(points, target_normals)
    T_result = held_to_geometry(T, T_result, constraint)
    points = np.asarray(src.points)[matches[:, 0]] @ T_result[:3, :3].T + T_result[:3, 3]
    along = np.einsum("ij,ij->i", points - target_points, target_normals)
    rmse = float(np.sqrt(np.mean(along**2)))
    return StageResult(
        name,
        float(fit.fitness),
        rmse,
        T_result,
        int(constraint.weak.sum()),
        None,
        held_information(constraint, max(rmse, tol.PAIR_SIGMA_MM)),
        constraint,
    )


def _apart_mm(T_a: np.ndarray, T_b: np.ndarray, points: np.ndarray) -> float:
    """RMS distance (mm) between ``points`` (n, 3) moved by ``T_a`` and by ``T_b`` (a seeded
    sample of 2,000)."""
    sample = points[
        np.random.default_rng(0).choice(len(points), min(len(points), 2000), replace=False)
    ]
    apart = sample @ (T_a[:3, :3] - T_b[:3, :3]).T + (T_a[:3, 3] - T_b[:3, 3])
    return float(np.sqrt(np.mean(np.sum(apart**2, axis=1))))


def data_layer_stage(
    pair: ThinnedPair, last: StageResult, max_move_mm: float | None = None
) -> StageResult | None:
    """The data layer from the geometric stage ``last``: the texture feature settles the
    motions ``last``'s geometry left weak (:func:`alignment.texture_fit.fit_texture`, on the
    pair at :data:`tol.DATA_LAYER_VOXEL_MM`); None when the texture does not agree well
    enough to be used (:data:`tol.MIN_FEATURE_AGREEMENT`), or moved the source over the
    overlap by more than ``max_move_mm``; where the move is not limited (None), also when it
    agrees no better than where the geometry left it (:data:`tol.MIN_AGREEMENT_GAIN`)."""
    assert last.constraint is not None  # align runs the data layer only on a held stage
    source, target = pair.clouds_at(tol.DATA_LAYER_VOXEL_MM)
    pixel = max(
        tol.TEXTURE_PIXEL_MM,
        tol.TEXTURE_PIXEL_SPACINGS
        * max(pair.source.spacing_mm or 0.0, pair.target.spacing_mm or 0.0),
    )
    fit = fit_texture(source, target, last.T_target_source, last.constraint, pixel_mm=pixel)
    moved_mm = _apart_mm(fit.T_target_source, last.T_target_source, source.points)
    no_gain = fit.agreement < fit.agreement_start + tol.MIN_AGREEMENT_GAIN
    if fit.agreement < tol.MIN_FEATURE_AGREEMENT or (
        no_gain if max_move_mm is None else moved_mm > max_move_mm
    ):
        logger.info(
            "texture feature agrees %.2f after the data layer (%.2f before it), "
            "which moved it %.3f mm: the geometric result is kept",
            fit.agreement,
            fit.agreement_start,
            moved_mm,
        )
        return None
    return StageResult(
        "data_layer",
        last.fitness,
        last.rmse_mm,
        fit.T_target_source,
        last.weak_directions,
        fit.agreement,
        last.information + fit.information,
        last.constraint,
    )


def is_flat(cloud: Cloud) -> bool:
    """Whether the surface's geometry leaves some motion unheld (a plane, a straight moulding:
    :mod:`alignment.constraint`)."""
    usable = np.isfinite(cloud.normals).all(axis=1)
    return bool(constraint_of(cloud.points[usable], cloud.normals[usable]).weak.any())


def align(
    source: Cloud,
    target: Cloud,
    *,
    T_init: np.ndarray | None = None,
    data_layer: bool | None = None,
    levels: Mapping[float, tuple[Cloud, Cloud]] | None = None,
    texture_max_move_mm: float | None = None,
) -> AlignmentResult:
    """Align ``source`` to ``target`` (same frame) from ``T_init`` (default identity): the
    correction ``T_target_source`` (4, 4) that moves the source's points (in the frame they
    were given, e.g. the room frame as the arm believed it) onto the target, with what each
    stage achieved. The initial (only for a source far off), main (repeated until under its
    RMSE threshold) and detailed stages, then the data layer (when ``data_layer``; default:
    where the geometry leaves some motion free and both carry a feature), used where the
    texture agrees. A flat source aligned without the feature is flagged. ``levels``: the two
    already thinned to some stages' voxel sizes (:class:`ThinnedPair`).
    ``texture_max_move_mm``: the most the data layer may move the source from where the
    geometry left it (None: any distance; :data:`tol.TEXTURE_MAX_MOVE_MM` where ``T_init``
    is the arm's own pose)."""
    T = np.eye(4) if T_init is None else np.asarray(T_init, dtype=float)
    pair = ThinnedPair(source, target, levels)
    stages = [run_stage("main", pair, T, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM)]
    if (
        stages[0].fitness < tol.MIN_FITNESS or stages[0].rmse_mm > tol.FAR_OFF_RMSE_MM
    ):  # far off: the large radius first
        stages = [run_stage("initial", pair, T, tol.INITIAL_VOXEL_MM, tol.INITIAL_DISTANCE_MM)]
        stages.append(
            run_stage(
                "main", pair, stages[-1].T_target_source, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM
            )
        )
    converged = stages[-1].rmse_mm < tol.MAIN_RMSE_MM
    while not converged and len(stages) < tol.MAIN_ROUNDS + 1:
        stages.append(
            run_stage(
                "main", pair, stages[-1].T_target_source, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM
            )
        )
        converged = stages[-1].rmse_mm < tol.MAIN_RMSE_MM
        if stages[-1].rmse_mm >= stages[-2].rmse_mm * 0.999:
            break
    has_feature = source.feature is not None and target.feature is not None
    stages.append(
        run_stage(
            "detailed",
            pair,
            stages[-1].T_target_source,
            tol.DETAILED_VOXEL_MM,
            tol.DETAILED_DISTANCE_MM,
            tol.DETAILED_ROBUST_MM,
            tol.DETAILED_ITERATIONS,
        )
    )
    use_data_layer = (
        data_layer if data_layer is not None else (has_feature and stages[-1].weak_directions > 0)
    )
    if use_data_layer and not has_feature:
        raise ValueError("the data layer needs a texture feature on both clouds")
    textured = (
        data_layer_stage(pair, stages[-1], texture_max_move_mm)
        if use_data_layer and stages[-1].constraint is not None
        else None
    )
    stages += [textured] if textured is not None else []
    last = stages[-1]
    flagged = _flag(last, T, bool(use_data_layer))
    return AlignmentResult(
        last.T_target_source,
        last.fitness,
        last.rmse_mm,
        converged,
        last.name,
        tuple(stages),
        flagged,
        bool(flagged) and not _flag(last, T, bool(use_data_layer), count_weak=False),
    )


def _flag(
    last: StageResult, T_init: np.ndarray, texture_tried: bool, *, count_weak: bool = True
) -> str:
    """Why a result should not be used without a look ("" if it can); ``count_weak``: whether
    too few held motions is a reason."""
    correction = float(np.linalg.norm(last.T_target_source[:3, 3] - T_init[:3, 3]))
    if last.fitness < tol.MIN_FITNESS:
        return (
            f"only {100 * last.fitness:.0f} % of the points overlap "
            f"(at least {100 * tol.MIN_FITNESS:.0f} % needed)"
        )
    if count_weak and last.name != "data_layer" and last.weak_directions > tol.MAX_WEAK_DIRECTIONS:
        return f"the overlap's geometry holds only {6 - last.weak_directions} of the 6 motions" + (
            " and its texture does not agree between the two measurements" if texture_tried else ""
        )
    if last.rmse_mm > tol.MAX_RMSE_MM:
        return f"residual {last.rmse_mm:.3f} mm RMS is above {tol.MAX_RMSE_MM} mm"
    if correction > tol.MAX_CORRECTION_MM:
        return (
            f"correction of {correction:.1f} mm is larger than the cell's errors can be "
            f"({tol.MAX_CORRECTION_MM} mm)"
        )
    return ""
