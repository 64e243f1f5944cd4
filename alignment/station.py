"""Aligning one station's measurements (a platform position at one lift height): the
automatic sequence one by one (each measurement's result, and the flags), a pose graph over
every overlapping pair from where the cell put them (the corrections), then the manual
measurements attached one by one to the aligned automatic ones.

The corrections come from the graph, not the sequence: on the virtual cell at scale 0.25 the
sequence, each measurement aligned to the part already aligned, left neighbours 0.15 mm
apart where the arm had left them 0.087 mm apart (an overlap that holds only some motions
fits them to a neighbour that is itself off along the others, and errors pass on along the
sequence); the graph over the pairs from the cell's poses, each pair weighed as knowing the
two to 0.1 mm and every measurement tied to its pose by the arm's 0.3 mm, left them
0.078 mm apart (docs/decisions/0016).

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


def graph_pairs(auto: Sequence[Cloud]) -> list[tuple[int, int]]:
    """The pose graph's pairs: measurements that overlap where the cell put them, each sharing
    at least :data:`tol.GRAPH_MIN_SHARED` of its points with the other."""
    return overlapping_pairs(auto, [np.eye(4)] * len(auto), min_shared=tol.GRAPH_MIN_SHARED)


def graph_corrections(auto: Sequence[Cloud], edges: Sequence[PairEdge], flagged: Sequence[int] = ()) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) from the pose graph over ``edges`` (computed from where the cell put
    the measurements), each measurement also tied there by the arm's accuracy
    (:func:`alignment.pose_graph.arm_prior`); edges of ``flagged`` measurements are left out,
    and measurements no edge reaches stay where the cell put them."""
    edges = [e for e in edges if e.i not in flagged and e.j not in flagged]
    result = [np.eye(4)] * len(auto)
    if not edges:
        return tuple(result)
    used = sorted({k for e in edges for k in (e.i, e.j)} | {0})
    index = {k: n for n, k in enumerate(used)}
    renumbered = [PairEdge(index[e.i], index[e.j], e.T_j_i, e.information, e.fitness) for e in edges]
    refined = optimise([np.eye(4)] * len(used), renumbered, [arm_prior(auto[k], np.eye(4)) for k in used],
                       about=np.mean([auto[k].points.mean(axis=0) for k in used], axis=0))
    for k, T in zip(used, refined):
        result[k] = T
    return tuple(result)


def finish_station(auto: Sequence[Cloud], manual: Sequence[Cloud], sequence: SequenceResult, edges: Sequence[PairEdge | None], *,
                   progress: Callable[[int, int, str], None] | None = None) -> StationAlignment:
    """The station's alignment: the pose graph's corrections (its ``edges``; None: a pair that
    did not overlap after all), the sequence's flagged measurements left out of it, then
    ``manual`` attached one by one; every measurement keeps its sequence result."""
    used = [e for e in edges if e is not None]
    corrections = graph_corrections(auto, used, sorted(sequence.flagged))
    attached = attach_each(manual, [moved(c, T) for c, T in zip(auto, corrections)], progress=progress)
    return StationAlignment((*corrections, *attached.corrections), (*sequence.results, *attached.results), len(used))


def align_station(auto: Sequence[Cloud], manual: Sequence[Cloud] = (), *, edge_map: EdgeMap | None = None,
                  progress: Callable[[int, int, str], None] | None = None) -> StationAlignment:
    """Align a station here: ``auto`` (room frame as believed, in the order taken; the first
    is the anchor) one by one, then over every overlapping pair, then ``manual`` attached."""
    sequence = align_sequence(auto, progress=progress)
    edges = (edge_map or in_process_edges(auto))(graph_pairs(auto), [np.eye(4)] * len(auto))
    return finish_station(auto, manual, sequence, edges, progress=progress)
