"""Alignment's inputs from the archive: a day's valid measurements by station, and one
measurement read as alignment's cloud in the room frame as the cell believed it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from alignment.cloud import Cloud
from alignment.texture import grid_spacing_mm, texture_feature
from cell.archive.store import POINTS, ArchiveError, measurements, read_record
from headdriver.scan import Scan


@dataclass(frozen=True)
class StationInputs:
    """One station's valid measurements of the day (folders: automatic, then manual, each in
    time order)."""

    platform_position: str
    lift_height_mm: float
    auto: tuple[Path, ...]
    manual: tuple[Path, ...]

    @property
    def key(self) -> str:
        """``P1/lift-0700mm``: the station's node below the day."""
        return f"{self.platform_position}/lift-{self.lift_height_mm:04.0f}mm"

    @property
    def folders(self) -> tuple[Path, ...]:
        return self.auto + self.manual


def day_inputs(archive: Path, day: str) -> list[StationInputs]:
    """The stations measured on ``day`` (YYYYMMDD), in the order their first measurement was
    taken; failed measurements are left out. ArchiveError when the day holds none."""
    if not (Path(archive) / day).is_dir():
        raise ArchiveError(
            f"{Path(archive) / day}: no measurements of day {day} in this archive "
            f"(`cell archive ls {archive}` lists them)"
        )
    grouped: dict[tuple[str, float], dict[str, list[Path]]] = {}
    for folder in measurements(archive, day):
        record = read_record(folder)
        if record["status"] == "ok":
            station = grouped.setdefault(
                (record["platform_position"], float(record["lift_height_mm"])),
                {"auto": [], "manual": []},
            )
            station[record["kind"]].append(folder)
    stations = [
        StationInputs(p, h, tuple(k["auto"]), tuple(k["manual"]))
        for (p, h), k in grouped.items()
        if k["auto"] or k["manual"]
    ]
    if not stations:
        raise ArchiveError(f"{Path(archive) / day}: no valid measurement to align on day {day}")
    return sorted(stations, key=lambda s: min(f.name for f in s.folders))


class PlacedCloud(NamedTuple):
    """A measurement's cloud in the believed room frame, and the ``T_room_head`` (4, 4) that
    put it there."""

    cloud: Cloud
    T_room_head: np.ndarray


def measurement_cloud(folder: Path, feature_cache: Path | None = None) -> PlacedCloud:
    """(cloud in the believed room frame, ``T_room_head`` (4, 4) it was put there with) of the
    measurement in ``folder``: its valid points with their normals, point spacing and texture
    feature; points without a normal are left out. The texture feature is read from
    ``feature_cache`` (a .npy file in the job's work folder) when it is there, and written to it
    when not, so that a resumed job does not compute it again. ArchiveError for a failed
    measurement (it has no points)."""
    record = read_record(folder)
    if record["status"] != "ok":
        raise ArchiveError(
            f"{folder}: a failed measurement has no points to align "
            f"({record.get('failure', 'no reason recorded')})"
        )
    T = np.asarray(record["pose"]["T_room_head"], dtype=float)
    scan = Scan.load_ply(Path(folder) / POINTS)
    keep = np.isfinite(scan.normals).all(axis=1)
    points, camera, pixel = (
        scan.points[keep].astype(np.float64),
        scan.camera[keep],
        scan.pixel[keep],
    )
    first = int(camera.min())
    spacing = grid_spacing_mm(points[camera == first], pixel[camera == first])
    feature = _feature(points, scan, keep, feature_cache, {first: spacing})
    cloud = Cloud(
        points @ T[:3, :3].T + T[:3, 3],
        scan.normals[keep].astype(np.float64) @ T[:3, :3].T,
        feature,
        spacing,
    )
    return PlacedCloud(cloud, T)


def _feature(
    points: np.ndarray,
    scan: Scan,
    keep: np.ndarray,
    cache: Path | None,
    spacings_mm: dict[int, float],
) -> np.ndarray | None:
    if scan.lab is None:
        return None
    if cache is not None and cache.is_file():
        feature = np.load(cache)
        if feature.shape == (len(points),):
            return feature.astype(np.float64)
    feature = texture_feature(
        points, scan.lab[keep], scan.camera[keep], scan.pixel[keep], spacings_mm=spacings_mm
    )
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        partial = cache.with_name(cache.name + ".partial.npy")
        np.save(partial, feature.astype(np.float32))
        partial.replace(cache)
    return feature
