"""Global refinement over every overlapping pair (a pose graph), so that the errors of a
sequence aligned one by one do not accumulate along it.

Nodes are the measurements, each with its correction ``T_aligned_believed`` (4, 4) from the
sequence (:mod:`alignment.sequence`); an edge is a detailed ICP between two measurements
that overlap, with Open3D's information matrix from their correspondences. Open3D's global
optimisation then spreads the residual disagreement over the graph, the first measurement
held fixed. Millimetres throughout: Open3D's Levenberg-Marquardt silently does nothing at
this scale (FACTS.md), so Gauss-Newton is used.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from itertools import combinations

import numpy as np
import open3d as o3d

from alignment import tolerances as tol
from alignment.icp import Cloud, run_stage, to_open3d

logger = logging.getLogger("scancell.alignment")
REGISTRATION = o3d.pipelines.registration


def overlapping_pairs(clouds: Sequence[Cloud], corrections: Sequence[np.ndarray], *, margin_mm: float = 0.0) -> list[tuple[int, int]]:
    """Index pairs (i < j) whose aligned bounding boxes overlap (by more than ``margin_mm``)."""
    boxes = []
    for cloud, T in zip(clouds, corrections):
        points = cloud.points @ T[:3, :3].T + T[:3, 3]
        boxes.append((points.min(axis=0), points.max(axis=0)))
    return [(i, j) for i, j in combinations(range(len(clouds)), 2)
            if np.all(np.minimum(boxes[i][1], boxes[j][1]) - np.maximum(boxes[i][0], boxes[j][0]) > margin_mm)]


def _edge(clouds: Sequence[Cloud], corrections: Sequence[np.ndarray], i: int, j: int) -> REGISTRATION.PoseGraphEdge | None:
    """The edge i -> j: cloud i registered onto cloud j (both as believed), from their corrections."""
    start = np.linalg.inv(corrections[j]) @ corrections[i]
    fit = run_stage("pair", clouds[i], clouds[j], start, tol.DETAILED_VOXEL_MM, tol.DETAILED_DISTANCE_MM)
    if fit.fitness < tol.MIN_FITNESS / 2:
        return None
    information = REGISTRATION.get_information_matrix_from_point_clouds(
        to_open3d(clouds[i], tol.DETAILED_VOXEL_MM), to_open3d(clouds[j], tol.DETAILED_VOXEL_MM), tol.DETAILED_DISTANCE_MM,
        fit.T_target_source)
    uncertain = abs(i - j) > 1  # loop closures may be pruned; neighbours in the sequence are trusted
    return REGISTRATION.PoseGraphEdge(i, j, fit.T_target_source, information, uncertain=uncertain)


def refine(clouds: Sequence[Cloud], corrections: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) refined over every overlapping pair; the first measurement's is kept."""
    graph = REGISTRATION.PoseGraph()
    for T in corrections:
        graph.nodes.append(REGISTRATION.PoseGraphNode(np.array(T)))
    for i, j in overlapping_pairs(clouds, corrections):
        edge = _edge(clouds, corrections, i, j)
        if edge is not None:
            graph.edges.append(edge)
    option = REGISTRATION.GlobalOptimizationOption(max_correspondence_distance=tol.DETAILED_DISTANCE_MM,
                                                   edge_prune_threshold=0.25, reference_node=0)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        REGISTRATION.global_optimization(graph, REGISTRATION.GlobalOptimizationGaussNewton(),
                                         REGISTRATION.GlobalOptimizationConvergenceCriteria(), option)
    refined = [np.array(node.pose) for node in graph.nodes]
    anchor = corrections[0] @ np.linalg.inv(refined[0])  # keep the first where the sequence put it
    return tuple(anchor @ T for T in refined)

