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
from dataclasses import dataclass
from itertools import combinations

import numpy as np
import open3d as o3d

from alignment import tolerances as tol
from alignment.icp import Cloud, ThinnedPair, run_stage
from alignment.sequence import moved, overlap_of

logger = logging.getLogger("scancell.alignment")
REGISTRATION = o3d.pipelines.registration


def overlapping_pairs(clouds: Sequence[Cloud], corrections: Sequence[np.ndarray], *, min_shared: float = 0.0) -> list[tuple[int, int]]:
    """Index pairs (i < j) whose aligned bounding boxes overlap, and where at least
    ``min_shared`` of one's points (a seeded sample of 2,000) lie in the other's box."""
    samples, boxes = [], []
    for cloud, T in zip(clouds, corrections):
        points = cloud.points @ T[:3, :3].T + T[:3, 3]
        boxes.append((points.min(axis=0), points.max(axis=0)))
        samples.append(points[np.random.default_rng(0).choice(len(points), min(len(points), 2000), replace=False)])

    def shared(i: int, j: int) -> float:
        return float(np.mean(np.all((samples[i] >= boxes[j][0]) & (samples[i] <= boxes[j][1]), axis=1)))
    return [(i, j) for i, j in combinations(range(len(clouds)), 2)
            if np.all(np.minimum(boxes[i][1], boxes[j][1]) > np.maximum(boxes[i][0], boxes[j][0]))
            and max(shared(i, j), shared(j, i)) >= max(min_shared, 1e-9)]


@dataclass(frozen=True)
class PairEdge:
    """Measurement ``i`` registered onto measurement ``j`` (both as believed): ``T_j_i`` (4, 4),
    Open3D's ``information`` (6, 6) from their correspondences, and the match's ``fitness``."""

    i: int
    j: int
    T_j_i: np.ndarray
    information: np.ndarray
    fitness: float


def pair_edge(cloud_i: Cloud, cloud_j: Cloud, correction_i: np.ndarray, correction_j: np.ndarray, i: int, j: int) -> PairEdge | None:
    """The edge i -> j from the detailed ICP between two measurements, started from their
    corrections (4, 4); None when they hardly overlap after all. Each edge is independent of
    the others (the nightly job computes them in parallel)."""
    start = np.linalg.inv(correction_j) @ correction_i
    source, target = overlap_of(moved(cloud_i, start), [cloud_j])
    if source is None or target is None:
        return None
    pair = ThinnedPair(moved(source, np.linalg.inv(start)), target)
    fit = run_stage("pair", pair, start, tol.DETAILED_VOXEL_MM, tol.DETAILED_DISTANCE_MM)
    if fit.fitness < tol.MIN_FITNESS / 2 or fit.weak_directions > tol.MAX_WEAK_DIRECTIONS:
        return None
    return PairEdge(i, j, fit.T_target_source, fit.information, fit.fitness)


def arm_prior(cloud: Cloud, correction: np.ndarray, *, sigma_mm: float = tol.ARM_PRIOR_MM) -> np.ndarray:
    """(6, 6) the information that a measurement stays within ``sigma_mm`` of where
    ``correction`` (4, 4) put it, every one of its points in every direction (a seeded sample
    of 2,000 of them): what the arm's own accuracy says, for the motions no overlap holds."""
    sample = cloud.points[np.random.default_rng(0).choice(len(cloud.points), min(len(cloud.points), 2000), replace=False)]
    points = sample @ correction[:3, :3].T + correction[:3, 3]
    information = np.zeros((6, 6))
    for axis in np.eye(3):
        jacobian = np.hstack([np.cross(points, axis), np.broadcast_to(axis, points.shape)])
        information += jacobian.T @ jacobian
    return information / (len(points) * sigma_mm**2)


def optimise(corrections: Sequence[np.ndarray], edges: Sequence[PairEdge], priors: Sequence[np.ndarray | None] = (), *,
             distance_mm: float = tol.DETAILED_DISTANCE_MM) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) refined by Open3D's global optimisation over ``edges`` and, per
    measurement, an optional prior (6, 6) information tying it to its correction (an edge to
    the first measurement, which is kept fixed). Neighbours in the sequence are trusted, other
    edges (loop closures) may be pruned."""
    graph = REGISTRATION.PoseGraph()
    for T in corrections:
        graph.nodes.append(REGISTRATION.PoseGraphNode(np.array(T)))
    for edge in edges:
        graph.edges.append(REGISTRATION.PoseGraphEdge(edge.i, edge.j, np.array(edge.T_j_i), np.array(edge.information),
                                                      uncertain=abs(edge.i - edge.j) > 1))
    for k, prior in enumerate(priors):
        if k > 0 and prior is not None:
            graph.edges.append(REGISTRATION.PoseGraphEdge(k, 0, np.linalg.inv(corrections[0]) @ corrections[k], np.array(prior),
                                                          uncertain=False))
    option = REGISTRATION.GlobalOptimizationOption(max_correspondence_distance=distance_mm, edge_prune_threshold=0.25, reference_node=0)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        REGISTRATION.global_optimization(graph, REGISTRATION.GlobalOptimizationGaussNewton(),
                                         REGISTRATION.GlobalOptimizationConvergenceCriteria(), option)
    refined = [np.array(node.pose) for node in graph.nodes]
    anchor = corrections[0] @ np.linalg.inv(refined[0])  # keep the first where the sequence put it
    return tuple(anchor @ T for T in refined)


def refine(clouds: Sequence[Cloud], corrections: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) refined over every overlapping pair; the first measurement's is kept."""
    edges = [pair_edge(clouds[i], clouds[j], corrections[i], corrections[j], i, j) for i, j in overlapping_pairs(clouds, corrections)]
    return optimise(corrections, [e for e in edges if e is not None], [arm_prior(c, T) for c, T in zip(clouds, corrections)])
