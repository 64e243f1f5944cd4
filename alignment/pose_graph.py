"""Global refinement over every overlapping pair (a pose graph), so that the errors of a
sequence aligned one by one do not accumulate along it. Solved by our own linear least
squares in small motions, not Open3D's global optimisation (docs/decisions/0016).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud, bounds, inside
from alignment.constraint import cross_matrix, motion_about, placement_information, twist_about
from alignment.icp import align
from alignment.levels import ThinnedCloud
from alignment.results import AlignmentResult
from alignment.sequence import source_box, target_box

logger = logging.getLogger("scancell.alignment")


def overlap_summary(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(box low (3,), box high (3,), a seeded sample of up to 2,000 of ``points`` (n, 3)):
    what :func:`pairs_of_summaries` needs of a measurement."""
    sample = points[
        np.random.default_rng(0).choice(len(points), min(len(points), 2000), replace=False)
    ]
    return (*bounds(points), sample)


def pairs_of_summaries(
    summaries: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], *, min_shared: float = 0.0
) -> list[tuple[int, int]]:
    """Index pairs (i < j) of measurements (each its :func:`overlap_summary`) whose bounding
    boxes, each widened by :data:`tol.PAIR_BOX_MARGIN_MM` on every side, overlap, and where at
    least ``min_shared`` of one's sample lies in the other's widened box."""
    margin = tol.PAIR_BOX_MARGIN_MM
    low, high = [s[0] - margin for s in summaries], [s[1] + margin for s in summaries]

    def shared(i: int, j: int) -> float:
        return float(np.mean(inside(summaries[i][2], low[j], high[j])))

    return [
        (i, j)
        for i, j in combinations(range(len(summaries)), 2)
        if np.all(np.minimum(high[i], high[j]) > np.maximum(low[i], low[j]))
        and max(shared(i, j), shared(j, i)) >= max(min_shared, 1e-9)
    ]


def overlapping_pairs(
    clouds: Sequence[Cloud], corrections: Sequence[np.ndarray], *, min_shared: float = 0.0
) -> list[tuple[int, int]]:
    """Index pairs (i < j) whose aligned bounding boxes overlap, and where at least
    ``min_shared`` of one's points (a seeded sample of 2,000) lie in the other's box."""
    return pairs_of_summaries(
        [
            overlap_summary(c.points @ T[:3, :3].T + T[:3, 3])
            for c, T in zip(clouds, corrections, strict=True)
        ],
        min_shared=min_shared,
    )


@dataclass(frozen=True)
class PairEdge:
    """Measurement ``i`` registered onto measurement ``j`` (both as believed): ``T_j_i`` (4, 4),
    the ``information`` (6, 6) its final matches give about the motion, the match's
    ``fitness``, and the alignment's whole ``result`` (what the measurement's record keeps)."""

    i: int
    j: int
    T_j_i: np.ndarray
    information: np.ndarray
    fitness: float
    result: AlignmentResult | None = None

    @property
    def usable(self) -> bool:
        """Whether the graph may use this edge: its alignment was not flagged, or flagged only
        for holding too few motions (its information is nil along those it does not hold)."""
        return self.result is None or not self.result.flagged or self.result.held_in_part


def pair_edge(
    cloud_i: Cloud | ThinnedCloud,
    cloud_j: Cloud | ThinnedCloud,
    correction_i: np.ndarray,
    correction_j: np.ndarray,
    i: int,
    j: int,
) -> PairEdge | None:
    """The edge i -> j: measurement i aligned onto measurement j (:func:`alignment.icp.align`,
    every stage it needs), each cut to what overlaps the other, started from their corrections
    (4, 4); None when they do not overlap after all. Either cloud may come thinned already
    (:class:`alignment.levels.ThinnedCloud`, both or neither), the overlap then found on its
    finest level. From the cell's poses the data layer may move a pair no farther than the
    arm's errors can be (:data:`tol.TEXTURE_MAX_MOVE_MM`). A flagged alignment makes an edge
    the graph does not use, unless it holds some motions soundly (:attr:`PairEdge.usable`).
    Each edge is independent of the others (the nightly job computes them in parallel)."""
    start = np.linalg.inv(correction_j) @ correction_i
    levels_i, levels_j = (
        c if isinstance(c, ThinnedCloud) else ThinnedCloud({0.0: c}) for c in (cloud_i, cloud_j)
    )
    source: ThinnedCloud | None
    source = levels_i.moved(start)
    target = levels_j.cropped(*target_box(source.finest))
    source = None if target is None else source.cropped(*source_box(target.finest))
    if source is None or target is None:
        return None
    source = source.moved(np.linalg.inv(start))
    levels = {v: (source.levels[v], target.levels[v]) for v in source.levels if v > 0.0}
    result = align(
        source.finest,
        target.finest,
        T_init=start,
        levels=levels,
        texture_max_move_mm=tol.TEXTURE_MAX_MOVE_MM,
    )
    last = result.stages[-1] if result.stages else None
    if last is None or last.information is None:
        return PairEdge(
            i, j, np.array(start, dtype=float), np.zeros((6, 6)), result.fitness, result
        )
    return PairEdge(i, j, result.T_target_source, last.information, result.fitness, result)


def arm_prior(
    cloud: Cloud, correction: np.ndarray, *, sigma_mm: float = tol.ARM_PRIOR_MM
) -> np.ndarray:
    """(6, 6) the information that a measurement stays within ``sigma_mm`` of where
    ``correction`` (4, 4) put it, every one of its points in every direction (a seeded sample
    of 2,000 of them): what the arm's own accuracy says, for the motions no overlap holds."""
    sample = cloud.points[
        np.random.default_rng(0).choice(
            len(cloud.points), min(len(cloud.points), 2000), replace=False
        )
    ]
    return placement_information(
        sample @ correction[:3, :3].T + correction[:3, 3], np.eye(3), sigma_mm
    )


def _about(information: np.ndarray, about: np.ndarray) -> np.ndarray:
    """``information`` (6, 6) about the frame's origin, re-expressed for twists about ``about``."""
    to_origin = np.eye(6)
    to_origin[3:, :3] = cross_matrix(about)
    return to_origin.T @ information @ to_origin


def _solve(
    n: int,
    fixed: np.ndarray,
    edges: list[tuple[int, int, np.ndarray, np.ndarray]],
    priors: list[tuple[int, np.ndarray, np.ndarray]],
) -> np.ndarray:
    """(n, 6) small motions minimising the weighed edge and prior misfits, the first ``fixed``
    (6,). ``edges``: (i, j, information (6, 6), measured twist (6,)); ``priors``: (k,
    information (6, 6), target twist (6,))."""
    normal, right = np.zeros((6 * n, 6 * n)), np.zeros(6 * n)
    for i, j, weight, measured in edges:
        a, b = slice(6 * i, 6 * i + 6), slice(6 * j, 6 * j + 6)
        normal[a, a] += weight
        normal[b, b] += weight
        normal[a, b] -= weight
        normal[b, a] -= weight
        right[a] += weight @ measured
        right[b] -= weight @ measured
    for k, weight, target in priors:
        normal[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] += weight
        right[6 * k : 6 * k + 6] += weight @ target
    solved = np.concatenate([fixed, np.zeros(6 * (n - 1))])
    if n > 1:
        solved[6:] = np.linalg.lstsq(
            normal[6:, 6:], right[6:] - normal[6:, :6] @ fixed, rcond=None
        )[0]
    return solved.reshape(n, 6)


def optimise(
    corrections: Sequence[np.ndarray],
    edges: Sequence[PairEdge],
    priors: Sequence[np.ndarray | None] = (),
    *,
    about: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:
    """Corrections (4, 4) that best agree with ``edges`` (each: correction i = correction j
    times ``T_j_i``, weighed by its information) and, per measurement, its prior (6, 6)
    information tying it to its given correction; the first is kept as it is. Solved in
    small motions about ``about`` (default: the origin of the frame; give the station's
    centre).

    Nodes are the measurements, each with its correction ``T_aligned_believed`` (4, 4); an
    edge is a detailed ICP between two measurements that overlap, with what its matches say
    about the motion (nothing along the motions the overlap leaves free, and no surer for
    having many points: :func:`alignment.constraint.held_information`); each measurement's
    prior ties it to where the cell put it by the arm's accuracy, which settles what no edge
    holds. Corrections are tenths of a millimetre and thousandths of a degree, so the graph
    is one linear least-squares problem in small motions. Open3D's global optimisation was
    tried first: in millimetres its Levenberg-Marquardt does nothing
    (docs/library-traps.md), and its line process weighs loop closures by their information
    along z, which is nil on a wall (z runs along it), and pruned every one."""
    about = np.zeros(3) if about is None else np.asarray(about, dtype=float)
    start = np.array([twist_about(T, about) for T in corrections])
    edge_terms = [
        (e.i, e.j, _about(e.information, about), twist_about(e.T_j_i, about)) for e in edges
    ]
    prior_terms = [(k, _about(p, about), start[k]) for k, p in enumerate(priors) if p is not None]
    solved = _solve(len(corrections), start[0], edge_terms, prior_terms)
    return (np.array(corrections[0], dtype=float), *(motion_about(x, about) for x in solved[1:]))
