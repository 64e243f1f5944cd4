"""Aligning one station's measurements (a platform position at one lift height): every
overlapping pair of automatic measurements aligned from where the cell put them (the edges),
the pose graph over them (the corrections), then the manual measurements attached one by one
to the aligned automatic ones.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud
from alignment.pose_graph import (
    PairEdge,
    arm_prior,
    optimise,
    overlapping_pairs,
    pair_edge,
    pairs_of_summaries,
)
from alignment.results import AlignmentResult
from alignment.sequence import attach_each, moved

logger = logging.getLogger("scancell.alignment")

EdgeMap = Callable[[Sequence[tuple[int, int]], Sequence[np.ndarray]], Sequence[PairEdge | None]]
"""Computes the pose graph's edges for index pairs from the corrections (each edge is
independent of the others: the nightly job spreads them over its workers)."""


@dataclass(frozen=True)
class StationAlignment:
    """Per measurement (automatic, then manual): the correction (4, 4) and its alignment's
    result (None for the anchor); ``edges``: the pose graph's edges used (0: no graph);
    ``graph_edges``: those edges themselves (indices of the automatic measurements), for the
    model's graph across stations (:mod:`alignment.model_graph`).

    Corrections are room-frame transforms ``T_aligned_believed`` (4, 4), one per
    measurement, automatic ones first, then manual ones, in the order given. A flagged
    alignment is recorded and not applied (docs/decisions/0015)."""

    corrections: tuple[np.ndarray, ...]
    results: tuple[AlignmentResult | None, ...]
    edges: int
    graph_edges: tuple[PairEdge, ...] = ()

    @property
    def flagged(self) -> dict[int, str]:
        """Index -> why, for every measurement whose alignment should be looked at."""
        return {k: r.flagged for k, r in enumerate(self.results) if r is not None and r.flagged}


def in_process_edges(clouds: Sequence[Cloud]) -> EdgeMap:
    """An :data:`EdgeMap` computing every edge here, one after the other."""

    def edges(
        pairs: Sequence[tuple[int, int]], corrections: Sequence[np.ndarray]
    ) -> list[PairEdge | None]:
        return [
            pair_edge(clouds[i], clouds[j], corrections[i], corrections[j], i, j) for i, j in pairs
        ]

    return edges


def graph_pairs(auto: Sequence[Cloud]) -> list[tuple[int, int]]:
    """The pose graph's pairs: measurements that overlap where the cell put them, each sharing
    at least :data:`tol.GRAPH_MIN_SHARED` of its points with the other."""
    return overlapping_pairs(auto, [np.eye(4)] * len(auto), min_shared=tol.GRAPH_MIN_SHARED)


def graph_pairs_of(
    summaries: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]],
) -> list[tuple[int, int]]:
    """:func:`graph_pairs` from each measurement's :func:`alignment.pose_graph.overlap_summary`
    (where the cell put it), without its points."""
    return pairs_of_summaries(summaries, min_shared=tol.GRAPH_MIN_SHARED)


def graph_corrections(auto: Sequence[Cloud], edges: Sequence[PairEdge]) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) from the pose graph over the usable ``edges`` (computed from where
    the cell put the measurements), each measurement also tied there by the arm's accuracy
    (:func:`alignment.pose_graph.arm_prior`); measurements no usable edge reaches stay where
    the cell put them. A flagged edge takes no part, unless it was flagged only for holding
    too few motions: the graph then uses those it holds, nothing along the rest.

    The corrections come from the graph, not from aligning each measurement to those already
    aligned: an overlap that holds only some motions fits them to a neighbour that is itself
    off along the others, and errors pass on along the sequence (docs/decisions/0016)."""
    edges = [e for e in edges if e.usable]
    result = [np.eye(4)] * len(auto)
    if not edges:
        return tuple(result)
    used = sorted({k for e in edges for k in (e.i, e.j)} | {0})
    index = {k: n for n, k in enumerate(used)}
    renumbered = [
        PairEdge(index[e.i], index[e.j], e.T_j_i, e.information, e.fitness) for e in edges
    ]
    refined = optimise(
        [np.eye(4)] * len(used),
        renumbered,
        [arm_prior(auto[k], np.eye(4)) for k in used],
        about=np.mean([auto[k].points.mean(axis=0) for k in used], axis=0),
    )
    for k, T in zip(used, refined, strict=True):
        result[k] = T
    return tuple(result)


def sequence_results(count: int, edges: Sequence[PairEdge]) -> tuple[AlignmentResult | None, ...]:
    """Per automatic measurement (``count``, in the order made), the alignment its record
    keeps: the best-fitting unflagged edge to one made before it, else to any other, else its
    best edge that holds some motions, else its best-fitting edge (flagged: no usable edge
    reaches it); None for the first (the anchor). The automatic sequence is the edges taken
    in the order the measurements were made (docs/decisions/0017)."""
    results: list[AlignmentResult | None] = [None]
    for k in range(1, count):
        touching = [e for e in edges if k in (e.i, e.j) and e.result is not None]
        ranked = sorted(
            touching,
            key=lambda e: (
                e.usable,
                not cast(AlignmentResult, e.result).flagged,  # touching: results not None
                min(e.i, e.j) < k,
                e.fitness,
            ),
            reverse=True,
        )
        results.append(
            ranked[0].result
            if ranked
            else AlignmentResult(
                np.eye(4),
                0.0,
                float("inf"),
                False,
                "none",
                (),
                "overlaps no other measurement of its station",
            )
        )
    return tuple(results)


def finish_station(
    auto: Sequence[Cloud],
    manual: Sequence[Cloud],
    edges: Sequence[PairEdge | None],
    *,
    progress: Callable[[int, int, str], None] | None = None,
) -> StationAlignment:
    """The station's alignment: the pose graph's corrections over its ``edges`` (None: a pair
    that did not overlap after all), then ``manual`` attached one by one to the automatic
    measurements as corrected; each automatic measurement's result from its edges
    (:func:`sequence_results`)."""
    found = [e for e in edges if e is not None]
    corrections = graph_corrections(auto, found)
    attached = attach_each(
        manual,
        [moved(c, T) for c, T in zip(auto, corrections, strict=True)] if manual else [],
        progress=progress,
    )
    return StationAlignment(
        (*corrections, *attached.corrections),
        (*sequence_results(len(auto), found), *attached.results),
        sum(e.usable for e in found),
        tuple(e for e in found if e.usable),
    )


def align_station(
    auto: Sequence[Cloud],
    manual: Sequence[Cloud] = (),
    *,
    edge_map: EdgeMap | None = None,
    progress: Callable[[int, int, str], None] | None = None,
) -> StationAlignment:
    """Align a station here: ``auto`` (room frame as believed, in the order taken; the first
    is the anchor) over every overlapping pair, then ``manual`` attached."""
    edges = (edge_map or in_process_edges(auto))(graph_pairs(auto), [np.eye(4)] * len(auto))
    return finish_station(auto, manual, edges, progress=progress)
