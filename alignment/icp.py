"""Aligning one measurement to what is already aligned: the ICP stages (Open3D, legacy
point-to-plane; millimetres throughout, every tolerance in :mod:`alignment.tolerances`).

``align(source, target)`` returns the correction ``T_target_source`` (4, 4) that moves the
source's points (in the frame they were given, e.g. the room frame as the arm believed it)
onto the target, with what each stage achieved, in an :class:`AlignmentResult`. A result
that does not deserve trust is flagged, never silently used.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from alignment import tolerances as tol
from alignment.constraint import constraint_of, held_information, held_to_geometry

logger = logging.getLogger("scancell.alignment")
REGISTRATION = o3d.pipelines.registration


@dataclass(frozen=True)
class Cloud:
    """A measurement's points to align: ``points`` (n, 3) float64 mm, ``normals`` (n, 3) unit,
    ``feature`` (n,) float in [0, 1] (the data layer's texture feature) or None, and
    ``spacing_mm``, the typical distance between neighbouring points (estimated from the
    points when not given). Arrays are read-only copies."""

    points: np.ndarray
    normals: np.ndarray
    feature: np.ndarray | None = None
    spacing_mm: float | None = None

    def __post_init__(self) -> None:
        for name in ("points", "normals", "feature"):
            value = getattr(self, name)
            if value is None:
                continue
            value = np.array(value, dtype=np.float64)
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if self.points.shape != self.normals.shape or self.points.ndim != 2 or self.points.shape[1] != 3:
            raise ValueError(f"points and normals must both be (n, 3), got {self.points.shape} and {self.normals.shape}")
        if self.feature is not None and self.feature.shape != (len(self.points),):
            raise ValueError(f"feature must be ({len(self.points)},), got {self.feature.shape}")
        if self.spacing_mm is None and len(self.points) > 1:
            object.__setattr__(self, "spacing_mm", estimate_spacing_mm(self.points))


def estimate_spacing_mm(points: np.ndarray) -> float:
    """The median distance (mm) from a point to its nearest neighbour, over up to 2,000 points
    of ``points`` (n, 3) (a seeded sample)."""
    sample = np.random.default_rng(0).choice(len(points), min(len(points), 2000), replace=False)
    distances, _ = cKDTree(points).query(points[sample], k=2)
    return float(np.median(distances[:, 1]))


@dataclass(frozen=True)
class StageResult:
    """One stage: ``fitness`` the fraction of source points with a correspondence, ``rmse_mm``
    the point-to-plane RMS over those correspondences, and the correction after it."""

    name: str
    fitness: float
    rmse_mm: float
    T_target_source: np.ndarray = field(repr=False)
    weak_directions: int = 0
    """How many of the six motions the overlap's geometry could not hold (:mod:`alignment.constraint`);
    a geometric stage leaves them where it started."""
    feature_agreement: float | None = None
    """Data layer: the correlation of the texture feature over the final matches (1: the two
    measurements see the same texture there; near 0: the feature is noise)."""
    information: np.ndarray | None = field(default=None, repr=False)
    """(6, 6) what the final matches say about the motion (:func:`alignment.constraint.held_information`)."""


@dataclass(frozen=True)
class AlignmentResult:
    """The correction ``T_target_source`` (4, 4), the final ``fitness`` and ``rmse_mm``,
    whether the main ICP ``converged`` under its threshold, the last ``stage`` run, every
    stage's result, and ``flagged``: why the operator should look ("" when fine)."""

    T_target_source: np.ndarray
    fitness: float
    rmse_mm: float
    converged: bool
    stage: str
    stages: tuple[StageResult, ...]
    flagged: str = ""
    held_in_part: bool = False
    """Flagged only because the overlap holds too few of the six motions: along those it holds
    the result is sound (a pose graph may use them), along the others it stayed where it started."""

    def to_dict(self) -> dict:
        """JSON-ready, for a node's metadata."""
        return {"T_target_source": self.T_target_source.tolist(), "fitness": round(self.fitness, 4), "rmse_mm": round(self.rmse_mm, 5),
                "converged": self.converged, "stage": self.stage, "flagged": self.flagged, "held_in_part": self.held_in_part,
                "stages": [{"name": s.name, "fitness": round(s.fitness, 4), "rmse_mm": round(s.rmse_mm, 5),
                            "weak_directions": s.weak_directions} for s in self.stages]}


def to_open3d(cloud: Cloud, voxel_mm: float | None, max_points: int | None = None) -> o3d.geometry.PointCloud:
    """``cloud`` as an Open3D cloud, thinned to ``voxel_mm`` voxels (None: every point) and
    then to at most ``max_points`` (a seeded random subset); the feature rides in all three
    colour channels (FACTS.md)."""
    result = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(cloud.points)))  # Open3D takes writable buffers only
    result.normals = o3d.utility.Vector3dVector(np.array(cloud.normals))
    if cloud.feature is not None:
        result.colors = o3d.utility.Vector3dVector(np.repeat(cloud.feature[:, None], 3, axis=1))
    if voxel_mm:
        result = result.voxel_down_sample(max(voxel_mm, cloud.spacing_mm or 0.0))
    if max_points is not None and len(result.points) > max_points:
        keep = np.sort(np.random.default_rng(0).choice(len(result.points), max_points, replace=False))
        result = result.select_by_index(keep.tolist())
    return result


def search_radius_mm(distance_mm: float, source: Cloud, target: Cloud) -> float:
    """``distance_mm``, widened to :data:`tol.SPACINGS_PER_RADIUS` point spacings of the sparser cloud."""
    return max(distance_mm, tol.SPACINGS_PER_RADIUS * max(source.spacing_mm or 0.0, target.spacing_mm or 0.0))


def _criteria() -> REGISTRATION.ICPConvergenceCriteria:
    return REGISTRATION.ICPConvergenceCriteria(relative_fitness=tol.RELATIVE_FITNESS, relative_rmse=tol.RELATIVE_RMSE,
                                               max_iteration=tol.ITERATIONS)


class ThinnedPair:
    """A source and a target as Open3D clouds, thinned once per voxel size and reused by
    every stage that asks for that size (the source also cut to :data:`tol.SOURCE_POINTS`)."""

    def __init__(self, source: Cloud, target: Cloud) -> None:
        self.source, self.target = source, target
        self._made: dict[float | None, tuple[o3d.geometry.PointCloud, o3d.geometry.PointCloud]] = {}

    def at(self, voxel_mm: float | None) -> tuple[o3d.geometry.PointCloud, o3d.geometry.PointCloud]:
        if voxel_mm not in self._made:
            self._made[voxel_mm] = (to_open3d(self.source, voxel_mm, tol.SOURCE_POINTS), to_open3d(self.target, voxel_mm))
        return self._made[voxel_mm]


def run_stage(name: str, pair: ThinnedPair, T: np.ndarray, voxel_mm: float | None, distance_mm: float,
              data_layer: bool = False) -> StageResult:
    """One ICP stage of ``pair`` from the correction ``T``: point-to-plane, held to what the
    overlap's geometry constrains (:func:`alignment.constraint.held_to_geometry`), or coloured
    ICP over the texture feature (free in every direction); ``distance_mm`` is widened to the
    points' spacing."""
    src, dst = pair.at(voxel_mm)
    distance = search_radius_mm(distance_mm, pair.source, pair.target)
    if data_layer:
        fit = REGISTRATION.registration_colored_icp(src, dst, distance, T, REGISTRATION.TransformationEstimationForColoredICP(
            lambda_geometric=tol.DATA_LAYER_WEIGHT), _criteria())
    else:
        fit = REGISTRATION.registration_icp(src, dst, distance, T, REGISTRATION.TransformationEstimationPointToPlane(), _criteria())
    matches = np.asarray(fit.correspondence_set)
    if len(matches) < 10:
        return StageResult(name, float(fit.fitness), float("inf"), np.array(T, dtype=float))
    T_result = np.array(fit.transformation)
    points = np.asarray(src.points)[matches[:, 0]] @ T_result[:3, :3].T + T_result[:3, 3]
    target_points, target_normals = np.asarray(dst.points)[matches[:, 1]], np.asarray(dst.normals)[matches[:, 1]]
    constraint = constraint_of(points, target_normals)
    if not data_layer:
        T_result = held_to_geometry(T, T_result, constraint)
        points = np.asarray(src.points)[matches[:, 0]] @ T_result[:3, :3].T + T_result[:3, 3]
    along = np.einsum("ij,ij->i", points - target_points, target_normals)
    agreement = _feature_agreement(src, dst, matches) if data_layer else None
    rmse = float(np.sqrt(np.mean(along**2)))
    return StageResult(name, float(fit.fitness), rmse, T_result, int(constraint.weak.sum()), agreement,
                       held_information(constraint, max(rmse, tol.PAIR_SIGMA_MM)))


def _feature_agreement(source: o3d.geometry.PointCloud, target: o3d.geometry.PointCloud, matches: np.ndarray) -> float:
    a, b = np.asarray(source.colors)[matches[:, 0], 0], np.asarray(target.colors)[matches[:, 1], 0]
    if a.std() < 1e-9 or b.std() < 1e-9:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def is_flat(cloud: Cloud) -> bool:
    """Whether the surface's geometry leaves some motion unheld (a plane, a straight moulding:
    :mod:`alignment.constraint`)."""
    usable = np.isfinite(cloud.normals).all(axis=1)
    return bool(constraint_of(cloud.points[usable], cloud.normals[usable]).weak.any())


def align(source: Cloud, target: Cloud, *, T_init: np.ndarray | None = None, data_layer: bool | None = None) -> AlignmentResult:
    """Align ``source`` to ``target`` (same frame) from ``T_init`` (default identity): the
    initial, main (repeated until under its RMSE threshold), then the data-layer stage (when
    ``data_layer``; default: where the source is flat and both carry a feature) or else the
    detailed stage. A flat source aligned without the feature is flagged."""
    T = np.eye(4) if T_init is None else np.asarray(T_init, dtype=float)
    pair = ThinnedPair(source, target)
    stages = [run_stage("main", pair, T, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM)]
    if stages[0].fitness < tol.MIN_FITNESS or stages[0].rmse_mm > tol.FAR_OFF_RMSE_MM:  # far off: the large radius first
        stages = [run_stage("initial", pair, T, tol.INITIAL_VOXEL_MM, tol.INITIAL_DISTANCE_MM)]
        stages.append(run_stage("main", pair, stages[-1].T_target_source, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM))
    converged = stages[-1].rmse_mm < tol.MAIN_RMSE_MM
    while not converged and len(stages) < tol.MAIN_ROUNDS + 1:
        stages.append(run_stage("main", pair, stages[-1].T_target_source, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM))
        converged = stages[-1].rmse_mm < tol.MAIN_RMSE_MM
        if stages[-1].rmse_mm >= stages[-2].rmse_mm * 0.999:
            break
    has_feature = source.feature is not None and target.feature is not None
    use_data_layer = data_layer if data_layer is not None else (has_feature and stages[-1].weak_directions > 0)
    if use_data_layer and data_layer is None and _agreement_at(pair, stages[-1].T_target_source) < tol.MIN_FEATURE_AGREEMENT / 2:
        use_data_layer = False  # the texture does not agree even roughly where the geometry left it: no use trying
    if use_data_layer:
        if not has_feature:
            raise ValueError("the data-layer ICP needs a texture feature on both clouds")
        textured = _data_layer(pair, stages[-1].T_target_source)
        stages += textured
        use_data_layer = _texture_registered(pair, stages[-len(textured) - 1].T_target_source, textured[-1])
    if not use_data_layer:
        start = next(s for s in reversed(stages) if s.name != "data_layer").T_target_source
        stages.append(run_stage("detailed", pair, start, tol.DETAILED_VOXEL_MM, tol.DETAILED_DISTANCE_MM))
    last, textured = stages[-1], any(s.name == "data_layer" for s in stages)
    flagged = _flag(last, T, textured)
    return AlignmentResult(last.T_target_source, last.fitness, last.rmse_mm, converged, last.name, tuple(stages), flagged,
                           bool(flagged) and not _flag(last, T, textured, count_weak=False))


def _agreement_at(pair: ThinnedPair, T: np.ndarray, voxel_mm: float = tol.MAIN_VOXEL_MM, distance_mm: float = tol.MAIN_DISTANCE_MM) -> float:
    """The texture feature's correlation over the matches at ``T`` (by default the main
    stage's: a cheap look before the data layer)."""
    src, dst = pair.at(voxel_mm)
    fit = REGISTRATION.evaluate_registration(src, dst, search_radius_mm(distance_mm, pair.source, pair.target), T)
    matches = np.asarray(fit.correspondence_set)
    return _feature_agreement(src, dst, matches) if len(matches) >= 10 and src.has_colors() and dst.has_colors() else 0.0


def _texture_registered(pair: ThinnedPair, T_start: np.ndarray, last: StageResult) -> bool:
    """Whether the data layer's ``last`` pass may be used: its texture agreement is at least
    :data:`tol.MIN_FEATURE_AGREEMENT` and higher than where it started from ``T_start``
    (over the same matches' radius), by :data:`tol.MIN_AGREEMENT_GAIN`."""
    after = last.feature_agreement or 0.0
    if after < tol.MIN_FEATURE_AGREEMENT:  # no need to look where it started
        logger.info("texture feature agrees only %.2f after the data layer: the geometric result is kept", after)
        return False
    before = _agreement_at(pair, T_start, tol.DATA_LAYER_VOXEL_MM, tol.DATA_LAYER_DISTANCES_MM[-1])
    if after < before + tol.MIN_AGREEMENT_GAIN:
        logger.info("texture feature agrees %.2f after the data layer, %.2f before it: the geometric result is kept", after, before)
        return False
    return True


def _data_layer(pair: ThinnedPair, T: np.ndarray) -> list[StageResult]:
    """The data layer's passes (:data:`tol.DATA_LAYER_DISTANCES_MM`) from ``T``, stopped after
    the first where the texture does not agree (the result will not be used)."""
    stages: list[StageResult] = []
    for distance in tol.DATA_LAYER_DISTANCES_MM:
        stages.append(run_stage("data_layer", pair, stages[-1].T_target_source if stages else T, tol.DATA_LAYER_VOXEL_MM, distance, True))
        if (stages[-1].feature_agreement or 0.0) < tol.MIN_FEATURE_AGREEMENT:
            break
    return stages


def _flag(last: StageResult, T_init: np.ndarray, texture_tried: bool, *, count_weak: bool = True) -> str:
    """Why a result should not be used without a look ("" if it can); ``count_weak``: whether
    too few held motions is a reason."""
    correction = float(np.linalg.norm(last.T_target_source[:3, 3] - T_init[:3, 3]))
    if last.fitness < tol.MIN_FITNESS:
        return f"only {100 * last.fitness:.0f} % of the points overlap (at least {100 * tol.MIN_FITNESS:.0f} % needed)"
    if count_weak and last.name != "data_layer" and last.weak_directions > tol.MAX_WEAK_DIRECTIONS:
        return (f"the overlap's geometry holds only {6 - last.weak_directions} of the 6 motions"
                + (" and its texture does not agree between the two measurements" if texture_tried else ""))
    if last.rmse_mm > tol.MAX_RMSE_MM:
        return f"residual {last.rmse_mm:.3f} mm RMS is above {tol.MAX_RMSE_MM} mm"
    if correction > tol.MAX_CORRECTION_MM:
        return f"correction of {correction:.1f} mm is larger than the cell's errors can be ({tol.MAX_CORRECTION_MM} mm)"
    return ""
