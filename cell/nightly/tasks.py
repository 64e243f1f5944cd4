"""The nightly alignment's tasks, as Dask runs them on its workers: each takes folder paths
and small results and returns small results, so that no point cloud travels between processes
(docs/library-traps.md, "Dask")."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud
from alignment.join import join_stations
from alignment.levels import ThinnedCloud, thin
from alignment.pose_graph import PairEdge, overlap_summary, pair_edge
from alignment.sequence import merged, moved
from alignment.station import StationAlignment, finish_station
from cell.nightly.inputs import measurement_cloud

Kept = TypeVar("Kept")
CACHED_CLOUDS = 8
CACHED_THINNED = 64
_clouds: OrderedDict[str, Cloud] = OrderedDict()
_thinned: OrderedDict[str, ThinnedCloud] = OrderedDict()


def feature_path(work: Path, folder: Path) -> Path:
    """Where the job keeps a measurement's texture feature."""
    return Path(work) / "features" / f"{Path(folder).name}.npy"


def thinned_path(work: Path, folder: Path) -> Path:
    """Where the job keeps a measurement's thinned levels."""
    return Path(work) / "thinned" / f"{Path(folder).name}.npz"


def _kept(cache: OrderedDict[str, Kept], key: str, size: int, read: Callable[[], Kept]) -> Kept:
    """``cache``'s entry for ``key``, read once and kept among the ``size`` last used: a worker
    keeps what it has read (up to :data:`CACHED_CLOUDS` whole clouds and :data:`CACHED_THINNED`
    thinned ones), since a station's tasks read the same measurements again."""
    if key not in cache:
        cache[key] = read()
        while len(cache) > size:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return cache[key]


def cloud_of(folder: str | Path, work: str | Path) -> Cloud:
    """A measurement's whole cloud in the room frame as believed
    (:func:`cell.nightly.inputs.measurement_cloud`), cached in this process."""
    return _kept(
        _clouds,
        str(folder),
        CACHED_CLOUDS,
        lambda: measurement_cloud(Path(folder), feature_path(Path(work), Path(folder))).cloud,
    )


def _save_thinned(path: Path, thinned: ThinnedCloud) -> None:
    arrays: dict[str, Any] = {}  # Any: numpy's stub checks each ** value against allow_pickle
    for voxel, cloud in thinned.levels.items():
        arrays[f"points_{voxel}"], arrays[f"normals_{voxel}"] = (
            cloud.points,
            cloud.normals.astype(np.float32),
        )
        arrays[f"spacing_{voxel}"] = np.array(cloud.spacing_mm or 0.0)
        if cloud.feature is not None:
            arrays[f"feature_{voxel}"] = cloud.feature.astype(np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial.npz")
    np.savez(partial, **arrays)
    partial.replace(path)


def _read_thinned(path: Path) -> ThinnedCloud:
    with np.load(path) as saved:
        voxels = sorted(
            float(key.split("_", 1)[1]) for key in saved.files if key.startswith("points_")
        )
        return ThinnedCloud(
            {
                v: Cloud(
                    saved[f"points_{v}"],
                    saved[f"normals_{v}"],
                    saved[f"feature_{v}"] if f"feature_{v}" in saved.files else None,
                    float(saved[f"spacing_{v}"]) or None,
                )
                for v in voxels
            }
        )


def thinned_of(folder: str | Path, work: str | Path) -> ThinnedCloud:
    """A prepared measurement's thinned levels (as :func:`prepare_task` kept them), cached in
    this process. They are always read back from their file, so that every worker computes with
    the same numbers whichever prepared the measurement."""
    return _kept(
        _thinned,
        str(folder),
        CACHED_THINNED,
        lambda: _read_thinned(thinned_path(Path(work), Path(folder))),
    )


def prepare_task(folder: str, work: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read one measurement, keep its texture feature and its thinned levels
    (:mod:`alignment.levels`) in the job's work folder; its overlap summary
    (:func:`alignment.pose_graph.overlap_summary`, where the cell put it), from which the
    station's pairs are found without reading its points again. The pose graph's edges, the
    graph and the join then read only the thinned levels; only manual measurements are read
    whole again."""
    cloud, path = cloud_of(folder, work), thinned_path(Path(work), Path(folder))
    if not path.is_file():
        _save_thinned(path, thin(cloud))
    return overlap_summary(cloud.points)


def edge_task(
    folder_i: str,
    folder_j: str,
    work: str,
    i: int,
    j: int,
    correction_i: np.ndarray | None = None,
    correction_j: np.ndarray | None = None,
) -> PairEdge | None:
    """One edge of a pose graph, from where the cell put the two measurements, or where their
    corrections (4, 4) put them."""
    return pair_edge(
        thinned_of(folder_i, work),
        thinned_of(folder_j, work),
        np.eye(4) if correction_i is None else correction_i,
        np.eye(4) if correction_j is None else correction_j,
        i,
        j,
    )


def placed_summary_task(
    folder: str, work: str, correction: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A prepared measurement's overlap summary where ``correction`` (4, 4) puts it."""
    points = thinned_of(folder, work).finest.points
    return overlap_summary(points @ correction[:3, :3].T + correction[:3, 3])


def finish_task(
    auto: list[str], manual: list[str], work: str, edges: list[PairEdge | None]
) -> StationAlignment:
    """A station's alignment from its edges, over the automatic measurements' finest thinned
    level (the data layer's voxels: no stage looks finer), manual measurements attached to it."""
    return finish_station(
        [thinned_of(f, work).finest for f in auto], [cloud_of(f, work) for f in manual], edges
    )


def station_cloud(folders: list[str], corrections: list[np.ndarray], work: str) -> Cloud:
    """A station's measurements as aligned, thinned to the main stage's voxels, as one cloud
    that keeps the measurements' own point spacing (as :mod:`alignment.levels` does): declared
    at the voxels' spacing, the detailed stage's radius widens with it and a true join of two
    lift heights comes out worse, flagged (``bench/align.py --stations P1:700 P1:1300``
    measures such a join)."""
    return merged(
        [
            moved(thinned_of(f, work).levels[tol.MAIN_VOXEL_MM], T)
            for f, T in zip(folders, corrections, strict=True)
        ]
    )


def join_task(
    work: str,
    stations: list[list[str]],
    corrections: list[list[np.ndarray]],
    platform_moved: list[bool],
) -> list[dict | None]:
    """Every station after the first joined onto those before it
    (:func:`alignment.join.join_stations`; ``platform_moved``: per station, whether the platform
    was moved to it from the one before): per station None (the anchor) or
    {"T_model_station", "result"}; a flagged join is recorded with the identity, not applied."""
    results = join_stations(
        [
            station_cloud(folders, Ts, work)
            for folders, Ts in zip(stations, corrections, strict=True)
        ],
        platform_moved,
    )
    return [
        None
        if r is None
        else {
            "T_model_station": (np.eye(4) if r.flagged else r.T_target_source).tolist(),
            "result": r.to_dict(),
        }
        for r in results
    ]
