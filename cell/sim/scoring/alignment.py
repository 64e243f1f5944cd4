"""Alignment scored against the virtual truth (reports, benchmarks and tests only): how far
apart overlapping measurements put the same surface points, against where they truly were."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from alignment.constraint import motion_about
from cell.sim.scoring.measurement import surface_rows, transform_error

if TYPE_CHECKING:
    from cell.sim.room.surfaces import Surface


def _overlap_apart(
    points_head: list[np.ndarray],
    T_believed: list[np.ndarray],
    T_true: list[np.ndarray],
    corrections: list[np.ndarray],
) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    """Per overlapping pair (i < j): (i, j, which of i's points lie in j's true box, (m, 3) how
    far apart the two put them)."""
    true_room = [p @ T[:3, :3].T + T[:3, 3] for p, T in zip(points_head, T_true, strict=True)]
    pairs = []
    for i in range(len(points_head)):
        for j in range(i + 1, len(points_head)):
            inside = np.all(
                (true_room[i] >= true_room[j].min(axis=0))
                & (true_room[i] <= true_room[j].max(axis=0)),
                axis=1,
            )
            if (
                inside.mean() < 0.1
                and np.all(
                    (true_room[j] >= true_room[i].min(axis=0))
                    & (true_room[j] <= true_room[i].max(axis=0)),
                    axis=1,
                ).mean()
                < 0.1
            ):
                continue
            via_i = corrections[i] @ T_believed[i]
            via_j = corrections[j] @ T_believed[j] @ np.linalg.inv(T_true[j]) @ T_true[i]
            pairs.append(
                (
                    i,
                    j,
                    inside,
                    points_head[i][inside] @ (via_i[:3, :3] - via_j[:3, :3]).T
                    + (via_i[:3, 3] - via_j[:3, 3]),
                )
            )
    return pairs


def overlap_registration_errors_mm(
    points_head: list[np.ndarray],
    T_believed: list[np.ndarray],
    T_true: list[np.ndarray],
    corrections: list[np.ndarray],
) -> list[float]:
    """Per overlapping pair of measurements, the RMS distance (mm) between where the two put
    the same surface points once aligned: registration error over their overlap, blind to
    any error the whole set shares (the platform's, or the first measurement's). ``points_head``
    (n_k, 3) each in its head frame; ``T_believed`` and ``T_true`` each measurement's
    ``T_room_head`` as recorded and as it really was; ``corrections`` alignment's
    ``T_aligned_measured`` (identity: before alignment). Pairs overlap where at least a tenth
    of one's points fall in the other's true bounding box."""
    return _pair_rms(_overlap_apart(points_head, T_believed, T_true, corrections))


def _pair_rms(pairs: list[tuple[int, int, np.ndarray, np.ndarray]]) -> list[float]:
    return [float(np.sqrt(np.mean(np.sum(apart**2, axis=1)))) for _, _, _, apart in pairs]


def overlap_errors_by_direction_mm(
    points_head: list[np.ndarray],
    normals_head: list[np.ndarray],
    T_believed: list[np.ndarray],
    T_true: list[np.ndarray],
    corrections: list[np.ndarray],
) -> tuple[list[float], list[float]]:
    """:func:`overlap_registration_errors_mm` split per pair into (RMS along the surface's
    normal, RMS along the surface), by each point's normal ``normals_head`` (n_k, 3, head frame)."""
    return _split_by_direction(
        _overlap_apart(points_head, T_believed, T_true, corrections), normals_head, T_true
    )


def _split_by_direction(
    pairs: list[tuple[int, int, np.ndarray, np.ndarray]],
    normals_head: list[np.ndarray],
    T_true: list[np.ndarray],
) -> tuple[list[float], list[float]]:
    off, along = [], []
    for i, _, inside, apart in pairs:
        normal = normals_head[i][inside] @ T_true[i][:3, :3].T
        component = np.sum(apart * normal, axis=1)
        off.append(float(np.sqrt(np.mean(component**2))))
        along.append(
            float(np.sqrt(np.mean(np.sum((apart - component[:, None] * normal) ** 2, axis=1))))
        )
    return off, along


SCORED_POINTS = 2_000
"""Points of each measurement (with a normal, a seeded sample) that alignment is scored on."""
DATUM_POINTS = 20_000
"""Points of each measurement :func:`head_datum` is fitted on: ten times SCORED_POINTS, so that
the fitted turn about the head's axis does not wander with the sample drawn."""


def _samples(folder: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(scored points, their normals, datum points) (m, 3) float64, head frame, of the
    measurement in ``folder``."""
    from cell.archive.store import POINTS
    from headdriver.scan import Scan

    scan = Scan.load_ply(Path(folder) / POINTS)
    usable = np.flatnonzero(np.isfinite(scan.normals).all(axis=1))
    scored = usable[
        np.random.default_rng(0).choice(len(usable), min(len(usable), SCORED_POINTS), replace=False)
    ]
    datum = usable[
        np.random.default_rng(1).choice(len(usable), min(len(usable), DATUM_POINTS), replace=False)
    ]
    return (
        scan.points[scored].astype(np.float64),
        scan.normals[scored].astype(np.float64),
        scan.points[datum].astype(np.float64),
    )


def scored_sample(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(points, normals) (m, 3) float64, head frame: the seeded sample of at most
    SCORED_POINTS points with a normal of the measurement in ``folder`` that alignment is
    scored on."""
    return _samples(folder)[:2]


def head_datum(
    surface: Surface,
    points_head: list[np.ndarray],
    T_room_head: list[np.ndarray],
    iterations: int = 4,
) -> np.ndarray:
    """T_head_calibrated (4, 4): where the head frame of the measurements' calibration lies in
    the true head's frame, the one rigid motion that best puts every measurement's points
    (``points_head`` (n_k, 3) each, in the head frame of its calibration) on the true
    ``surface`` from its head's true pose ``T_room_head`` (4, 4 each) (Gauss-Newton on
    point-to-surface distance, :func:`cell.sim.scoring.measurement.surface_rows`). An
    estimated head calibration has such a datum, which the hand-eye calibration takes up; the
    virtual head's own calibration has none. Views from many directions hold all six of its
    motions."""
    centre, T = np.mean([p.mean(axis=0) for p in points_head], axis=0), np.eye(4)
    for _ in range(iterations):
        parts = [
            surface_rows(surface, p @ T[:3, :3].T + T[:3, 3], T_true, centre)
            for p, T_true in zip(points_head, T_room_head, strict=True)
        ]
        step = np.linalg.lstsq(
            np.concatenate([rows for rows, _ in parts]),
            np.concatenate([misfit for _, misfit in parts]),
            rcond=None,
        )[0]
        T = motion_about(step, centre) @ T
    return T


def _scored_measurements(
    aligned: dict, true_T_room_head: dict[str, list]
) -> tuple[list[dict], list[list[np.ndarray]]]:
    """The report's measurements with a true pose, and per measurement its (scored points,
    their normals, datum points, T_room_head believed, true, T_aligned_measured)."""
    from cell.archive.store import read_record

    entries = [
        m
        for station in aligned["stations"]
        for m in station["measurements"]
        if m["id"] in true_T_room_head
    ]
    rows = []
    for entry in entries:
        folder = Path(entry["folder"])
        rows.append(
            [
                *_samples(folder),
                np.asarray(read_record(folder)["pose"]["T_room_head"]),
                np.asarray(true_T_room_head[entry["id"]]),
                np.asarray(entry["T_aligned_measured"]),
            ]
        )
    return entries, rows


def _rms(values: list[float]) -> float:
    return round(float(np.sqrt(np.mean(np.square(values)))), 4) if values else float("nan")


def score_alignment(
    aligned: dict, true_T_room_head: dict[str, list], surface: Surface | None = None
) -> dict:
    """The alignment report ``aligned`` (:func:`cell.nightly.job.align_day`) scored against the
    heads' true poses (by measurement id): the RMS over overlapping pairs of
    :func:`overlap_registration_errors_mm` before and after, its largest pair after, the
    RMS after split off and along the surface (:func:`overlap_errors_by_direction_mm`), and the
    number of pairs (SCORED_POINTS of each measurement); on a
    day of several stations also the RMS before and after over the pairs across two stations
    (what their join put right) and their number. Given the true ``surface`` the measurements
    lie on, each true pose is first carried to the head frame of the measurements' calibration
    (:func:`head_datum`, whose size is reported: ``head_datum_mm``, ``head_datum_deg``), where
    the points truly were: scored against the mechanical head, two measurements exactly
    in place would be charged the datum turned by the motion between their views."""
    entries, rows = _scored_measurements(aligned, true_T_room_head)
    points, normals, datum_points, believed, true, corrections = (
        list(column) for column in zip(*rows, strict=True)
    )
    figures: dict = {}
    if surface is not None:
        datum = head_datum(surface, datum_points, true)
        true = [T @ datum for T in true]
        datum_mm, datum_deg = transform_error(datum, np.eye(4))
        figures.update(head_datum_mm=round(datum_mm, 4), head_datum_deg=round(datum_deg, 5))
    pairs_after = _overlap_apart(points, believed, true, corrections)
    before, after = (
        _pair_rms(_overlap_apart(points, believed, true, [np.eye(4)] * len(points))),
        _pair_rms(pairs_after),
    )
    off_wall, along_wall = _split_by_direction(pairs_after, normals, true)
    figures.update(
        {
            "rms_before_mm": _rms(before),
            "rms_after_mm": _rms(after),
            "max_pair_after_mm": round(max(after, default=float("nan")), 4),
            "rms_after_off_surface_mm": _rms(off_wall),
            "rms_after_along_surface_mm": _rms(along_wall),
            "pairs": len(after),
        }
    )
    if len(aligned["stations"]) > 1:
        station_of = {
            m["id"]: k
            for k, station in enumerate(aligned["stations"])
            for m in station["measurements"]
        }
        across = [
            station_of[entries[i]["id"]] != station_of[entries[j]["id"]]
            for i, j, _, _ in pairs_after
        ]
        figures.update(
            {
                "rms_across_stations_before_mm": _rms(
                    [e for e, a in zip(before, across, strict=True) if a]
                ),
                "rms_across_stations_after_mm": _rms(
                    [e for e, a in zip(after, across, strict=True) if a]
                ),
                "pairs_across_stations": sum(across),
            }
        )
    return figures
