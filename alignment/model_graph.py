"""The model's pose graph: on a day of several stations, every automatic measurement of the
stations whose join held is a node, over every pair that overlaps, within a station and across
two; solved once more on top of the joins (docs/decisions/0021).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from alignment import tolerances as tol
from alignment.constraint import placement_information
from alignment.pose_graph import PairEdge, optimise

logger = logging.getLogger("scancell.alignment")


def _delta_edge(
    edge: PairEdge, placements: Sequence[np.ndarray], corrections: Sequence[np.ndarray]
) -> PairEdge:
    i, j = edge.i, edge.j
    T = (
        placements[j]
        @ corrections[j]
        @ edge.T_j_i
        @ np.linalg.inv(corrections[i])
        @ np.linalg.inv(placements[i])
    )
    return PairEdge(i, j, T, edge.information, edge.fitness, edge.result)


def model_corrections(
    placements: Sequence[np.ndarray],
    corrections: Sequence[np.ndarray],
    edges: Sequence[PairEdge],
    samples: Sequence[np.ndarray],
) -> tuple[np.ndarray, ...]:
    """Per node, ``F_k`` (4, 4): its measurement's correction in the model.
    ``placements``: each node's station join ``J`` (4, 4); ``corrections``: its correction
    ``C`` (4, 4) within the station; ``edges``: between nodes (``T_j_i`` as the pose graph's
    edges have it, from the measurements as believed); ``samples``: each node's points
    (n, 3) mm, believed room frame, for the arm's prior.

    A join (:mod:`alignment.join`) places a whole station rigidly, by one ICP between two
    stations' clouds of 1 mm voxels. Where their overlap leaves a motion free (the band
    between two lift heights along a straight moulding) that motion stays where the lift left
    it, and each station's own graph may have bent it a little differently; refining the joins
    rigidly by the pairs across did not help: the stations are not rigid at that level. So
    every measurement is a node, over the stations' own edges (as their graphs found them) and
    the pairs across (each aligned by :func:`alignment.pose_graph.pair_edge` from where the
    joins put them).

    Node ``k`` (station ``a``, join ``J_a``, correction within its station ``C_k``) ends at
    ``F_k = delta_k @ J_a @ C_k``; the graph is solved for the small ``delta`` (the joins hold
    the platform's centimetres and degree, which the graph's linearisation would not). An
    edge ``F_i = F_j T_j_i`` is ``delta_i = delta_j (J_j C_j T_j_i C_i^-1 J_i^-1)``; each
    node is tied by the arm's accuracy (:data:`tol.ARM_PRIOR_MM`) to its station's placement
    ``F_k = J_a`` (``delta_k = J_a C_k^-1 J_a^-1``), as a station's graph ties it to where the
    cell put it. The first node (the anchor station's first measurement) stays. The edges'
    information is used as it was found, in the believed frame: the joins change what a
    millimetre of motion is by less than a hundredth."""
    usable = [_delta_edge(e, placements, corrections) for e in edges if e.usable]
    targets = [
        J @ np.linalg.inv(C) @ np.linalg.inv(J)
        for J, C in zip(placements, corrections, strict=True)
    ]
    placed = [
        s @ (J @ C)[:3, :3].T + (J @ C)[:3, 3]
        for s, J, C in zip(samples, placements, corrections, strict=True)
    ]
    priors = [placement_information(p, np.eye(3), tol.ARM_PRIOR_MM) for p in placed]
    about = np.mean(np.concatenate(placed), axis=0)
    deltas = optimise(targets, usable, priors, about=about) if usable else targets
    return tuple(delta @ J @ C for delta, J, C in zip(deltas, placements, corrections, strict=True))
