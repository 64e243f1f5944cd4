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
from alignment.pose_graph import PairEdge, overlap_summary, pair_edge
from alignment.sequence import merged, moved
from alignment.station import StationAlignment, finish_station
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


def prepare_task(folder: str, work: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read one measurement and keep its texture feature; its overlap summary
    (:func:`alignment.pose_graph.overlap_summary`, where the cell put it), from which the
    station's pairs are found without reading its points again."""
    return overlap_summary(cloud_of(folder, work)[0].points)


def edge_task(folder_i: str, folder_j: str, work: str, i: int, j: int) -> PairEdge | None:
    """One edge of a station's pose graph, from where the cell put the two measurements."""
    return pair_edge(cloud_of(folder_i, work)[0], cloud_of(folder_j, work)[0], np.eye(4), np.eye(4), i, j)


def finish_task(auto: list[str], manual: list[str], work: str, edges: list[PairEdge | None]) -> StationAlignment:
    """A station's alignment from its edges, manual measurements attached."""
    return finish_station([cloud_of(f, work)[0] for f in auto], [cloud_of(f, work)[0] for f in manual], edges)


def station_cloud(folders: list[str], corrections: list[np.ndarray], work: str) -> Cloud:
    """A station's measurements as aligned, thinned to the main stage's voxels, as one cloud."""
    parts = []
    for folder, T in zip(folders, corrections):
        cloud = cloud_of(folder, work)[0]
        thinned = to_open3d(moved(cloud, T), tol.MAIN_VOXEL_MM)
        normals = np.asarray(thinned.normals) / np.linalg.norm(np.asarray(thinned.normals), axis=1, keepdims=True)
        feature = np.asarray(thinned.colors)[:, 0] if cloud.feature is not None else None
        parts.append(Cloud(np.asarray(thinned.points), normals, feature, max(cloud.spacing_mm or 0.0, tol.MAIN_VOXEL_MM)))
    return merged(parts)


def join_task(work: str, stations: list[list[str]], corrections: list[list[np.ndarray]]) -> list[dict | None]:
    """Every station after the first joined onto those before it (:func:`alignment.join.join_stations`):
    per station None (the anchor) or {"T_model_station", "result"}; a flagged join is
    recorded with the identity, not applied."""
    results = join_stations([station_cloud(folders, Ts, work) for folders, Ts in zip(stations, corrections)])
    return [None if r is None else {"T_model_station": (np.eye(4) if r.flagged else r.T_target_source).tolist(), "result": r.to_dict()}
            for r in results]
