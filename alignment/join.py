"""Joining aligned stations into one model: each next station (its aligned measurements as
one cloud) is registered onto the model built so far, by the ICP stages where the platform
stood close to where it was believed, from the plane search where it stood centimetres off.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud, bounds
from alignment.plane_search import search_in_plane
from alignment.results import AlignmentResult
from alignment.sequence import align_to, cropped, merged, moved

logger = logging.getLogger("scancell.alignment")


def _near(model: Cloud, station: Cloud) -> Cloud | None:
    """The model's points within the search's reach of ``station``'s box."""
    low, high = bounds(station.points)
    return cropped([model], low - tol.SEARCH_MAX_SHIFT_MM, high + tol.SEARCH_MAX_SHIFT_MM)


def _searched(station: Cloud, model: Cloud, direct: AlignmentResult | None) -> AlignmentResult:
    """The join from the plane search's place, refined by the ICP stages; flagged (at the
    search's place, not applied) where the search finds no distinct place. ``direct``: the
    ICP's flagged result from where the station was believed, if it was tried."""
    near = _near(model, station)
    found = None if near is None else search_in_plane(station, near)
    if found is None or found.flagged:
        why = "overlaps nothing joined before it" if found is None else found.flagged
        return AlignmentResult(
            np.eye(4) if found is None else found.T_target_source,
            0.0,
            float("inf"),
            False,
            "plane_search",
            (),
            why if direct is None else f"{direct.flagged} where it was believed, and {why}",
        )
    logger.info(
        "station placed by the plane search (correlation %.2f, next %.2f): %.1f mm off",
        found.score,
        found.runner_up,
        np.linalg.norm(found.T_target_source[:3, 3]),
    )
    refined = align_to(moved(station, found.T_target_source), [model])
    T = refined.T_target_source @ found.T_target_source
    return AlignmentResult(
        T,
        refined.fitness,
        refined.rmse_mm,
        refined.converged,
        refined.stage,
        refined.stages,
        refined.flagged,
    )


def join_station(station: Cloud, model: Cloud, *, platform_moved: bool = True) -> AlignmentResult:
    """The correction ``T_model_station`` (4, 4) that puts ``station`` (room frame, as its own
    alignment left it) onto ``model``, in an :class:`~alignment.results.AlignmentResult`
    flagged when it should not be trusted. Where the platform was moved to the station
    (``platform_moved``: its position entered anew, good to centimetres) from the plane
    search's place; where it was not (the next lift height), from where it was believed, and
    from the search's place only if that is not good enough.

    The search replaced FPFH features matched by RANSAC, which on a carving that repeats
    matched a turn no platform can make: the search tries only the shifts and turns a platform
    can make, and flags a place that is not distinct (docs/decisions/0020)."""
    if platform_moved:
        return _searched(station, model, None)
    direct = align_to(station, [model])
    return direct if not direct.flagged else _searched(station, model, direct)


def join_stations(
    stations: Sequence[Cloud], platform_moved: Sequence[bool] | None = None
) -> tuple[AlignmentResult | None, ...]:
    """Each station after the first (the anchor) joined onto those before it; None for the
    anchor. ``platform_moved``: per station, whether the platform was moved to it from the
    station before (default: always). A flagged join is recorded and not applied
    (docs/decisions/0015)."""
    moved_to = list(platform_moved) if platform_moved is not None else [True] * len(stations)
    results: list[AlignmentResult | None]
    placed, results = [stations[0]], [None]
    for station, platform in zip(stations[1:], moved_to[1:], strict=True):
        result = join_station(station, merged(placed), platform_moved=platform)
        results.append(result)
        placed.append(station if result.flagged else moved(station, result.T_target_source))
    return tuple(results)
