"""Alignment scored against the virtual truth (reports, benchmarks and tests only): how far
apart overlapping measurements put the same surface points, against where they truly were."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _overlap_apart(points_head: list[np.ndarray], T_believed: list[np.ndarray], T_true: list[np.ndarray],
                   corrections: list[np.ndarray]) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    """Per overlapping pair (i < j): (i, j, which of i's points lie in j's true box, (m, 3) how far apart the two put them)."""
    true_room = [p @ T[:3, :3].T + T[:3, 3] for p, T in zip(points_head, T_true)]
    pairs = []
    for i in range(len(points_head)):
        for j in range(i + 1, len(points_head)):
            inside = np.all((true_room[i] >= true_room[j].min(axis=0)) & (true_room[i] <= true_room[j].max(axis=0)), axis=1)
            if inside.mean() < 0.1 and np.all((true_room[j] >= true_room[i].min(axis=0)) & (true_room[j] <= true_room[i].max(axis=0)),
                                              axis=1).mean() < 0.1:
                continue
            via_i = corrections[i] @ T_believed[i]
            via_j = corrections[j] @ T_believed[j] @ np.linalg.inv(T_true[j]) @ T_true[i]
            pairs.append((i, j, inside, points_head[i][inside] @ (via_i[:3, :3] - via_j[:3, :3]).T + (via_i[:3, 3] - via_j[:3, 3])))
    return pairs


def overlap_registration_errors_mm(points_head: list[np.ndarray], T_believed: list[np.ndarray], T_true: list[np.ndarray],
                                   corrections: list[np.ndarray]) -> list[float]:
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


def overlap_errors_by_direction_mm(points_head: list[np.ndarray], normals_head: list[np.ndarray], T_believed: list[np.ndarray],
                                   T_true: list[np.ndarray], corrections: list[np.ndarray]) -> tuple[list[float], list[float]]:
    """:func:`overlap_registration_errors_mm` split per pair into (RMS along the surface's
    normal, RMS along the surface), by each point's normal ``normals_head`` (n_k, 3, head frame)."""
    return _split_by_direction(_overlap_apart(points_head, T_believed, T_true, corrections), normals_head, T_true)


def _split_by_direction(pairs: list[tuple[int, int, np.ndarray, np.ndarray]], normals_head: list[np.ndarray],
                        T_true: list[np.ndarray]) -> tuple[list[float], list[float]]:
    off, along = [], []
    for i, _, inside, apart in pairs:
        normal = normals_head[i][inside] @ T_true[i][:3, :3].T
        component = np.sum(apart * normal, axis=1)
        off.append(float(np.sqrt(np.mean(component**2))))
        along.append(float(np.sqrt(np.mean(np.sum((apart - component[:, None] * normal) ** 2, axis=1)))))
    return off, along


def scored_sample(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(points, normals) (m, 3) float64, head frame: the seeded sample of at most 2,000 points
    with a normal of the measurement in ``folder`` that alignment is scored on."""
    from cell.archive import POINTS
    from headdriver.scan import Scan

    scan = Scan.load_ply(Path(folder) / POINTS)
    usable = np.flatnonzero(np.isfinite(scan.normals).all(axis=1))
    sample = usable[np.random.default_rng(0).choice(len(usable), min(len(usable), 2000), replace=False)]
    return scan.points[sample].astype(np.float64), scan.normals[sample].astype(np.float64)


def score_alignment(aligned: dict, true_T_room_head: dict[str, list]) -> dict:
    """The alignment report ``aligned`` (:func:`cell.align_job.align_day`) scored against the
    heads' true poses (by measurement id): the RMS over overlapping pairs of
    :func:`overlap_registration_errors_mm` before and after, its largest pair after, the
    RMS after split off and along the surface (:func:`overlap_errors_by_direction_mm`), and the
    number of pairs (2,000 points with a normal of each measurement, a seeded sample); on a
    day of several stations also the RMS before and after over the pairs across two stations
    (what their join put right) and their number."""
    from cell.archive import read_record

    entries = [m for station in aligned["stations"] for m in station["measurements"] if m["id"] in true_T_room_head]
    station_of = {m["id"]: k for k, station in enumerate(aligned["stations"]) for m in station["measurements"]}
    points, normals, believed, true, corrections = [], [], [], [], []
    for entry in entries:
        folder = Path(entry["folder"])
        sampled_points, sampled_normals = scored_sample(folder)
        points.append(sampled_points)
        normals.append(sampled_normals)
        believed.append(np.asarray(read_record(folder)["pose"]["T_room_head"]))
        true.append(np.asarray(true_T_room_head[entry["id"]]))
        corrections.append(np.asarray(entry["T_aligned_measured"]))
    pairs_after = _overlap_apart(points, believed, true, corrections)
    before, after = _pair_rms(_overlap_apart(points, believed, true, [np.eye(4)] * len(points))), _pair_rms(pairs_after)
    off_wall, along_wall = _split_by_direction(pairs_after, normals, true)
    across = [station_of[entries[i]["id"]] != station_of[entries[j]["id"]] for i, j, _, _ in pairs_after]

    def rms(values: list[float]) -> float:
        return round(float(np.sqrt(np.mean(np.square(values)))), 4) if values else float("nan")
    figures = {"rms_before_mm": rms(before), "rms_after_mm": rms(after), "max_pair_after_mm": round(max(after, default=float("nan")), 4),
               "rms_after_off_surface_mm": rms(off_wall), "rms_after_along_surface_mm": rms(along_wall), "pairs": len(after)}
    if len(aligned["stations"]) > 1:
        figures.update({"rms_across_stations_before_mm": rms([e for e, a in zip(before, across) if a]),
                        "rms_across_stations_after_mm": rms([e for e, a in zip(after, across) if a]), "pairs_across_stations": sum(across)})
    return figures
