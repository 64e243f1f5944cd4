"""Aligning one station's measurements (a platform position at one lift height): the
automatic sequence one by one, a pose graph over every overlapping pair of it, then the
manual measurements attached one by one to the aligned automatic ones.

Corrections are room-frame transforms ``T_aligned_believed`` (4, 4), one per measurement,
automatic ones first, then manual ones, in the order given. A flagged alignment is recorded
and not applied (docs/decisions/0015); a flagged measurement takes no part in the pose graph.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from alignment import tolerances as tol
from alignment.icp import AlignmentResult, Cloud
from alignment.pose_graph import PairEdge, arm_prior, optimise, overlapping_pairs, pair_edge
from alignment.sequence import SequenceResult, align_sequence, attach_each, moved

logger = logging.getLogger("scancell.alignment")

EdgeMap = Callable[[Sequence[tuple[int, int]], Sequence[np.ndarray]], Sequence[PairEdge | None]]
"""Computes the pose graph's edges for index pairs from the corrections (each edge is
independent of the others: the nightly job spreads them over its workers)."""


@dataclass(frozen=True)
class StationAlignment:
    """Per measurement (automatic, then manual): the correction (4, 4) and its alignment's
    result (None for the anchor); ``edges``: the pose graph's edges used (0: no graph)."""

    corrections: tuple[np.ndarray, ...]
    results: tuple[AlignmentResult | None, ...]
    edges: int

    @property
    def flagged(self) -> dict[int, str]:
        """Index -> why, for every measurement whose alignment should be looked at."""
        return {k: r.flagged for k, r in enumerate(self.results) if r is not None and r.flagged}


def in_process_edges(clouds: Sequence[Cloud]) -> EdgeMap:
    """An :data:`EdgeMap` computing every edge here, one after the other."""
    def edges(pairs: Sequence[tuple[int, int]], corrections: Sequence[np.ndarray]) -> list[PairEdge | None]:
        return [pair_edge(clouds[i], clouds[j], corrections[i], corrections[j], i, j) for i, j in pairs]
    return edges


def graph_pairs(auto: Sequence[Cloud], sequence: SequenceResult) -> list[tuple[int, int]]:
    """The pose graph's pairs: unflagged measurements that overlap, each sharing at least
    :data:`tol.GRAPH_MIN_SHARED` of its points with the other."""
    flagged = sequence.flagged
    return [(i, j) for i, j in overlapping_pairs(auto, sequence.corrections, min_shared=tol.GRAPH_MIN_SHARED)
            if i not in flagged and j not in flagged]


def refined_corrections(auto: Sequence[Cloud], corrections: Sequence[np.ndarray], edges: Sequence[PairEdge]) -> tuple[np.ndarray, ...]:
    """The sequence's corrections refined by the pose graph over ``edges``, each measurement
    also tied to its correction by the arm's accuracy (:func:`alignment.pose_graph.arm_prior`).
    Measurements no edge reaches keep their correction."""
    if not edges:
        return tuple(corrections)
    used = sorted({k for e in edges for k in (e.i, e.j)} | {0})
    index = {k: n for n, k in enumerate(used)}
    renumbered = [PairEdge(index[e.i], index[e.j], e.T_j_i, e.information, e.fitness) for e in edges]
    refined = optimise([corrections[k] for k in used], renumbered, [arm_prior(auto[k], corrections[k]) for k in used],
                       about=np.mean([auto[k].points.mean(axis=0) for k in used], axis=0))
    result = list(corrections)
    for k, T in zip(used, refined):
        result[k] = T
    return tuple(result)


def finish_station(auto: Sequence[Cloud], manual: Sequence[Cloud], sequence: SequenceResult, edges: Sequence[PairEdge | None], *,
                   progress: Callable[[int, int, str], None] | None = None) -> StationAlignment:
    """The station's alignment from its sequence and the pose graph's ``edges`` (None: a pair
    that did not overlap after all): refined, then ``manual`` attached one by one."""
    used = [e for e in edges if e is not None]
    corrections = refined_corrections(auto, sequence.corrections, used)
    attached = attach_each(manual, [moved(c, T) for c, T in zip(auto, corrections)], progress=progress)
    return StationAlignment((*corrections, *attached.corrections), (*sequence.results, *attached.results), len(used))


def align_station(auto: Sequence[Cloud], manual: Sequence[Cloud] = (), *, edge_map: EdgeMap | None = None,
                  progress: Callable[[int, int, str], None] | None = None) -> StationAlignment:
    """Align a station here: ``auto`` (room frame as believed, in the order taken; the first
    is the anchor) one by one, refined over their overlapping pairs, then ``manual`` attached."""
    sequence = align_sequence(auto, progress=progress)
    edges = (edge_map or in_process_edges(auto))(graph_pairs(auto, sequence), sequence.corrections)
    return finish_station(auto, manual, sequence, edges, progress=progress)
