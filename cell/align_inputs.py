"""A measurement of the archive as alignment's input: its valid points in the room frame as
the cell believed it (the record's ``T_room_head``), normals, and the texture feature."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from alignment.icp import Cloud
from alignment.texture import texture_feature
from cell.archive import POINTS, ArchiveError, read_record
from headdriver.scan import Scan


def measurement_cloud(folder: Path) -> tuple[Cloud, np.ndarray]:
    """(cloud in the believed room frame, ``T_room_head`` (4, 4) it was put there with) of the
    measurement in ``folder``; points without a normal are left out. ArchiveError for a
    failed measurement (it has no points)."""
    record = read_record(folder)
    if record["status"] != "ok":
        raise ArchiveError(f"{folder}: a failed measurement has no points to align ({record.get('failure', 'no reason recorded')})")
    T = np.asarray(record["pose"]["T_room_head"], dtype=float)
    scan = Scan.load_ply(Path(folder) / POINTS)
    keep = np.isfinite(scan.normals).all(axis=1)
    points = scan.points[keep].astype(np.float64)
    feature = texture_feature(points, scan.lab[keep], scan.camera[keep], scan.pixel[keep]) if scan.lab is not None else None
    return Cloud(points @ T[:3, :3].T + T[:3, 3], scan.normals[keep].astype(np.float64) @ T[:3, :3].T, feature), T
