"""The nightly job's last step on a day of several stations: the model's pose graph
(:mod:`alignment.model_graph`) over the joined stations' automatic measurements, with the pairs
that overlap across stations. A station whose join was flagged keeps its own alignment."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from alignment import tolerances as tol
from alignment.model_graph import model_corrections
from alignment.pose_graph import PairEdge, pairs_of_summaries
from alignment.station import StationAlignment
from cell.nightly import tasks as align_tasks
from cell.nightly.inputs import StationInputs

if TYPE_CHECKING:
    from distributed import Client

Member = tuple[int, int]
"""(station, measurement): a measurement by its station's index and its index in the station's
folders (automatic, then manual)."""
Summary = tuple[np.ndarray, np.ndarray, np.ndarray]
"""A measurement's :func:`alignment.pose_graph.overlap_summary`."""

logger = logging.getLogger("scancell.cell")


def _joined(joins: list[dict | None]) -> list[bool]:
    return [
        k == 0 or (join is not None and not join["result"]["flagged"])
        for k, join in enumerate(joins)
    ]


def _nearest(sample: np.ndarray, candidates: list[tuple[int, np.ndarray]]) -> int:
    """The node of ``candidates`` ((node, sample)) whose points' centre is nearest ``sample``'s."""
    centre = sample.mean(axis=0)
    return min(candidates, key=lambda c: float(np.linalg.norm(c[1].mean(axis=0) - centre)))[0]


def model_graph(
    client: Client,
    stations: list[StationInputs],
    results: list[StationAlignment],
    joins: list[dict | None],
    work: Path,
    say: Callable[[str, int, int, str], None],
) -> tuple[list[dict | None], dict[str, np.ndarray]]:
    """``joins`` with the pairs across stations each used (``pairs_across_stations``), and every
    joined measurement's correction in the model (folder -> ``T_aligned_measured`` (4, 4)).

    The graph holds every automatic measurement of the stations whose join held, with each
    station's own edges and every pair that overlaps across two stations, each such pair
    aligned on the job's workers from where the joins put the two. A station whose join was
    flagged keeps its own alignment (not joined). A manual measurement moves with the automatic
    measurement of its station nearest to it."""
    placed = [np.eye(4) if join is None else np.asarray(join["T_model_station"]) for join in joins]
    joined = _joined(joins)
    members = [
        (k, m)
        for k, station in enumerate(stations)
        if joined[k]
        for m in range(len(station.folders))
    ]
    auto = [(k, m) for k, m in members if m < len(stations[k].auto)]
    corrections = {(k, m): results[k].corrections[m] for k, m in members}
    in_model = {
        (k, m): placed[k] @ corrections[(k, m)] for k, m in members
    }  # where the join and the station's graph put each
    summaries = dict(
        zip(
            members,
            client.gather(
                [
                    client.submit(
                        align_tasks.placed_summary_task,
                        str(stations[k].folders[m]),
                        str(work),
                        in_model[(k, m)],
                        pure=False,
                    )
                    for k, m in members
                ]
            ),
            strict=True,
        )
    )
    node = {key: n for n, key in enumerate(auto)}
    placements = [in_model[a] for a in auto]
    across = _edges_across(client, stations, auto, summaries, placements, work, say)
    within = [
        PairEdge(node[(k, e.i)], node[(k, e.j)], e.T_j_i, e.information, e.fitness, e.result)
        for k in range(len(stations))
        if joined[k]
        for e in results[k].graph_edges
    ]
    believed = [
        (summaries[a][2] - T[:3, 3]) @ T[:3, :3] for a, T in zip(auto, placements, strict=True)
    ]  # back where the cell put them
    final = model_corrections(
        [placed[k] for k, _ in auto], [corrections[a] for a in auto], within + across, believed
    )
    counted = [
        None
        if join is None
        else {
            **join,
            "pairs_across_stations": sum(
                e.usable and k in (auto[e.i][0], auto[e.j][0]) for e in across
            ),
        }
        for k, join in enumerate(joins)
    ]
    return counted, _per_folder(stations, members, auto, summaries, in_model, final)


def _edges_across(
    client: Client,
    stations: list[StationInputs],
    auto: list[Member],
    summaries: dict[Member, Summary],
    placements: list[np.ndarray],
    work: Path,
    say: Callable[[str, int, int, str], None],
) -> list[PairEdge]:
    """The pose-graph edges of every pair of automatic measurements (nodes ``auto``, each
    where ``placements`` (4, 4) put it in the model) that overlap across two stations,
    aligned on the workers from there."""
    pairs = [
        (x, y)
        for x, y in pairs_of_summaries(
            [summaries[a] for a in auto], min_shared=tol.GRAPH_MIN_SHARED
        )
        if auto[x][0] != auto[y][0]
    ]
    say("join", 0, len(pairs), f"{len(pairs)} pairs across stations")
    folder = [str(stations[k].auto[m]) for k, m in auto]
    futures = [
        client.submit(
            align_tasks.edge_task,
            folder[x],
            folder[y],
            str(work),
            x,
            y,
            placements[x],
            placements[y],
            pure=False,
        )
        for x, y in pairs
    ]
    across = [e for e in client.gather(futures) if e is not None]
    say("join", len(pairs), len(pairs), f"{sum(e.usable for e in across)} of them used")
    return across


def _per_folder(
    stations: list[StationInputs],
    members: list[Member],
    auto: list[Member],
    summaries: dict[Member, Summary],
    in_model: dict[Member, np.ndarray],
    final: tuple[np.ndarray, ...],
) -> dict[str, np.ndarray]:
    """Each member's correction in the model: an automatic one its node's, a manual one where
    its join and station put it (``in_model``), moved as the station's nearest automatic one
    was."""
    by_node = dict(zip(auto, final, strict=True))
    result = {}
    for k, m in members:
        if (k, m) in by_node:
            result[str(stations[k].folders[m])] = by_node[(k, m)]
            continue
        candidates = [(n, summaries[a][2]) for n, a in enumerate(auto) if a[0] == k]
        if not candidates:
            result[str(stations[k].folders[m])] = in_model[(k, m)]
            continue
        nearest = auto[_nearest(summaries[(k, m)][2], candidates)]
        result[str(stations[k].folders[m])] = (
            by_node[nearest] @ np.linalg.inv(in_model[nearest]) @ in_model[(k, m)]
        )
    return result
