"""Aligning one measurement to what is already aligned: the ICP stages (Open3D, legacy
point-to-plane; millimetres throughout, every tolerance in :mod:`alignment.tolerances`).

``align(source, target)`` returns the correction ``T_target_source`` (4, 4) that moves the
source's points (in the frame they were given, e.g. the room frame as the arm believed it)
onto the target, with what each stage achieved, in an :class:`AlignmentResult`. A result
that does not deserve trust is flagged, never silently used.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from alignment import tolerances as tol

REGISTRATION = o3d.pipelines.registration


@dataclass(frozen=True)
class Cloud:
    """A measurement's points to align: ``points`` (n, 3) float64 mm, ``normals`` (n, 3) unit,
    ``feature`` (n,) float in [0, 1] (the data layer's texture feature) or None. Arrays are
    read-only copies."""

    points: np.ndarray
    normals: np.ndarray
    feature: np.ndarray | None = None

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


@dataclass(frozen=True)
class StageResult:
    """One stage: ``fitness`` the fraction of source points with a correspondence, ``rmse_mm``
    the point-to-plane RMS over those correspondences, and the correction after it."""

    name: str
    fitness: float
    rmse_mm: float
    T_target_source: np.ndarray = field(repr=False)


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

    def to_dict(self) -> dict:
        """JSON-ready, for a node's metadata."""
        return {"T_target_source": self.T_target_source.tolist(), "fitness": round(self.fitness, 4), "rmse_mm": round(self.rmse_mm, 5),
                "converged": self.converged, "stage": self.stage, "flagged": self.flagged,
                "stages": [{"name": s.name, "fitness": round(s.fitness, 4), "rmse_mm": round(s.rmse_mm, 5)} for s in self.stages]}


def to_open3d(cloud: Cloud, voxel_mm: float | None) -> o3d.geometry.PointCloud:
    result = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.array(cloud.points)))  # Open3D takes writable buffers only
    result.normals = o3d.utility.Vector3dVector(np.array(cloud.normals))
    if cloud.feature is not None:
        result.colors = o3d.utility.Vector3dVector(np.repeat(cloud.feature[:, None], 3, axis=1))
    return result.voxel_down_sample(voxel_mm) if voxel_mm else result


def _criteria() -> REGISTRATION.ICPConvergenceCriteria:
    return REGISTRATION.ICPConvergenceCriteria(relative_fitness=tol.RELATIVE_FITNESS, relative_rmse=tol.RELATIVE_RMSE,
                                               max_iteration=tol.ITERATIONS)


def run_stage(name: str, source: Cloud, target: Cloud, T: np.ndarray, voxel_mm: float | None, distance_mm: float,
           data_layer: bool = False) -> StageResult:
    """One ICP stage from the correction ``T``: point-to-plane, or coloured ICP over the texture feature."""
    src, dst = to_open3d(source, voxel_mm), to_open3d(target, voxel_mm)
    if data_layer:
        fit = REGISTRATION.registration_colored_icp(src, dst, distance_mm, T, REGISTRATION.TransformationEstimationForColoredICP(
            lambda_geometric=tol.DATA_LAYER_WEIGHT), _criteria())
    else:
        fit = REGISTRATION.registration_icp(src, dst, distance_mm, T, REGISTRATION.TransformationEstimationPointToPlane(), _criteria())
    return StageResult(name, float(fit.fitness), _plane_rmse_mm(src, dst, np.array(fit.transformation), distance_mm),
                       np.array(fit.transformation))


def _plane_rmse_mm(source: o3d.geometry.PointCloud, target: o3d.geometry.PointCloud, T: np.ndarray, distance_mm: float) -> float:
    """RMS of the point-to-plane distances of the source's points (moved by ``T``) to their
    nearest target point within ``distance_mm`` (along its normal): the misfit ICP minimises,
    free of the spacing of the points (which the point-to-point RMSE of thinned clouds is not)."""
    points = np.asarray(source.points) @ T[:3, :3].T + T[:3, 3]
    target_points, target_normals = np.asarray(target.points), np.asarray(target.normals)
    distances, nearest = cKDTree(target_points).query(points, distance_upper_bound=distance_mm)
    found = np.isfinite(distances)
    if not found.any():
        return float("inf")
    along = np.einsum("ij,ij->i", points[found] - target_points[nearest[found]], target_normals[nearest[found]])
    return float(np.sqrt(np.mean(along**2)))


def is_flat(cloud: Cloud) -> bool:
    """Whether the surface is too flat for geometry to hold a slide along it (:data:`tol.FLAT_NORMAL_SPREAD`)."""
    normals = cloud.normals[np.isfinite(cloud.normals).all(axis=1)]
    spread = np.sqrt(np.clip(np.linalg.eigvalsh(np.cov(normals.T)), 0.0, None))
    return bool(spread[1] < tol.FLAT_NORMAL_SPREAD)


def align(source: Cloud, target: Cloud, *, T_init: np.ndarray | None = None, data_layer: bool | None = None) -> AlignmentResult:
    """Align ``source`` to ``target`` (same frame) from ``T_init`` (default identity): the
    initial, main (repeated until under its RMSE threshold), then the data-layer stage (when
    ``data_layer``; default: where the source is flat and both carry a feature) or else the
    detailed stage. A flat source aligned without the feature is flagged."""
    T = np.eye(4) if T_init is None else np.asarray(T_init, dtype=float)
    stages = [run_stage("initial", source, target, T, tol.INITIAL_VOXEL_MM, tol.INITIAL_DISTANCE_MM)]
    converged = False
    for _ in range(tol.MAIN_ROUNDS):
        stages.append(run_stage("main", source, target, stages[-1].T_target_source, tol.MAIN_VOXEL_MM, tol.MAIN_DISTANCE_MM))
        converged = stages[-1].rmse_mm < tol.MAIN_RMSE_MM
        if converged or (len(stages) > 2 and stages[-1].rmse_mm >= stages[-2].rmse_mm * 0.999):
            break
    use_data_layer = data_layer if data_layer is not None else (source.feature is not None and target.feature is not None and is_flat(source))
    if use_data_layer:
        if source.feature is None or target.feature is None:
            raise ValueError("the data-layer ICP needs a texture feature on both clouds")
        for distance in tol.DATA_LAYER_DISTANCES_MM:
            stages.append(run_stage("data_layer", source, target, stages[-1].T_target_source, tol.DATA_LAYER_VOXEL_MM, distance, True))
    else:
        stages.append(run_stage("detailed", source, target, stages[-1].T_target_source, tol.DETAILED_VOXEL_MM, tol.DETAILED_DISTANCE_MM))
    last = stages[-1]
    return AlignmentResult(last.T_target_source, last.fitness, last.rmse_mm, converged, last.name, tuple(stages),
                           _flag(last, T, slide_free=not use_data_layer and is_flat(source)))


def _flag(last: StageResult, T_init: np.ndarray, *, slide_free: bool) -> str:
    """Why a result should not be used without a look ("" if it can)."""
    correction = float(np.linalg.norm(last.T_target_source[:3, 3] - T_init[:3, 3]))
    if last.fitness < tol.MIN_FITNESS:
        return f"only {100 * last.fitness:.0f} % of the points overlap (at least {100 * tol.MIN_FITNESS:.0f} % needed)"
    if slide_free:
        return "the surface is flat and no texture feature was used: geometry cannot hold a slide along it"
    if last.rmse_mm > tol.MAX_RMSE_MM:
        return f"residual {last.rmse_mm:.3f} mm RMS is above {tol.MAX_RMSE_MM} mm"
    if correction > tol.MAX_CORRECTION_MM:
        return f"correction of {correction:.1f} mm is larger than the cell's errors can be ({tol.MAX_CORRECTION_MM} mm)"
    return ""
