"""The nightly alignment's tasks, as Dask runs them on its workers: each takes folder paths
and small results (corrections, alignment results) and returns small results, so that no
point cloud travels between processes (FACTS.md). A worker keeps the clouds it has read (up
to :data:`CACHED_CLOUDS`), since a station's tasks read the same measurements again.
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import numpy as np

from alignment.icp import Cloud, to_open3d
from alignment.join import join_stations
from alignment.pose_graph import PairEdge, pair_edge
from alignment.sequence import SequenceResult, align_sequence, merged, moved
from alignment.station import StationAlignment, finish_station, graph_pairs
from alignment import tolerances as tol
from cell.align_inputs import measurement_cloud

CACHED_CLOUDS = 40
_clouds: OrderedDict[str, tuple[Cloud, np.ndarray]] = OrderedDict()


def feature_path(work: Path, folder: Path) -> Path:
    """Where the job keeps a measurement's texture feature."""
    return Path(work) / "features" / f"{Path(folder).name}.npy"


def cloud_of(folder: str | Path, work: str | Path) -> tuple[Cloud, np.ndarray]:
    """A measurement's cloud and believed ``T_room_head`` (:func:`cell.align_inputs.measurement_cloud`), cached in this process."""
    key = str(folder)
    if key not in _clouds:
        _clouds[key] = measurement_cloud(Path(folder), feature_path(Path(work), Path(folder)))
        while len(_clouds) > CACHED_CLOUDS:
            _clouds.popitem(last=False)
    _clouds.move_to_end(key)
    return _clouds[key]


def prepare_task(folder: str, work: str) -> int:
    """Read one measurement and keep its texture feature; its number of points."""
    return len(cloud_of(folder, work)[0].points)


def sequence_task(auto: list[str], work: str) -> tuple[SequenceResult, list[tuple[int, int]]]:
    """A station's automatic measurements aligned one by one, and the pose graph's pairs."""
    clouds = [cloud_of(f, work)[0] for f in auto]
    sequence = align_sequence(clouds)
    return sequence, graph_pairs(clouds, sequence)


def edge_task(folder_i: str, folder_j: str, work: str, correction_i: np.ndarray, correction_j: np.ndarray, i: int,
              j: int) -> PairEdge | None:
    """One edge of a station's pose graph."""
    return pair_edge(cloud_of(folder_i, work)[0], cloud_of(folder_j, work)[0], correction_i, correction_j, i, j)


def finish_task(auto: list[str], manual: list[str], work: str, sequence: SequenceResult,
                edges: list[PairEdge | None]) -> StationAlignment:
    """A station's alignment from its sequence and edges, manual measurements attached; its
    aligned points, thinned for joining stations, are kept in the work folder."""
    clouds = [cloud_of(f, work)[0] for f in auto]
    result = finish_station(clouds, [cloud_of(f, work)[0] for f in manual], sequence, edges)
    _save_station_cloud(Path(work) / "stations" / f"{_name(auto + manual)}.npz", [cloud_of(f, work)[0] for f in auto + manual],
                        result.corrections)
    return result


def _name(folders: list[str]) -> str:
    return Path(folders[0]).name


def _save_station_cloud(path: Path, clouds: list[Cloud], corrections: tuple[np.ndarray, ...]) -> None:
    parts = []
    for cloud, T in zip(clouds, corrections):
        thinned = to_open3d(moved(cloud, T), tol.MAIN_VOXEL_MM)
        feature = np.asarray(thinned.colors)[:, 0] if cloud.feature is not None else np.full(len(thinned.points), 0.5)
        parts.append(Cloud(np.asarray(thinned.points), np.asarray(thinned.normals), feature, max(cloud.spacing_mm or 0, tol.MAIN_VOXEL_MM)))
    station = merged(parts)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial.npz")
    np.savez(partial, points=station.points, normals=station.normals, feature=station.feature, spacing_mm=station.spacing_mm)
    partial.replace(path)


def station_cloud(work: str | Path, folders: list[str]) -> Cloud:
    """The aligned, thinned points of the station whose measurements are ``folders``."""
    with np.load(Path(work) / "stations" / f"{_name(folders)}.npz") as saved:
        normals = saved["normals"] / np.linalg.norm(saved["normals"], axis=1, keepdims=True)
        return Cloud(saved["points"], normals, saved["feature"], float(saved["spacing_mm"]))


def join_task(work: str, stations: list[list[str]]) -> list[dict | None]:
    """Every station after the first joined onto those before it (:func:`alignment.join.join_stations`):
    per station None (the anchor) or {"T_model_station", "result"}; a flagged join is
    recorded with the identity, not applied."""
    results = join_stations([station_cloud(work, folders) for folders in stations])
    return [None if r is None else {"T_model_station": (np.eye(4) if r.flagged else r.T_target_source).tolist(), "result": r.to_dict()}
            for r in results]
