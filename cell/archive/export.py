"""Exporting an archive node (a day, a platform position, a lift height, a kind, or one
measurement: any folder of the tree) for CloudCompare and similar tools, as E57 or PLY. Only
measurements with status "ok" are exported; the originals are only read.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, cast

import numpy as np
from scipy.spatial.transform import Rotation

from cell.archive.store import POINTS, RECORD, ArchiveError, read_record
from headdriver.scan import LAB_NAMES, read_ply_columns
from scancolour.srgb import NO_COLOUR_RGB, lab_to_srgb8

if TYPE_CHECKING:
    from typing_extensions import Buffer

POINT_NAMES, NORMAL_NAMES = ("x", "y", "z"), ("nx", "ny", "nz")

PLY_PROPERTIES = (
    ("x", "f8"),
    ("y", "f8"),
    ("z", "f8"),
    ("nx", "f4"),
    ("ny", "f4"),
    ("nz", "f4"),
    ("cielab_l", "f4"),
    ("cielab_a", "f4"),
    ("cielab_b", "f4"),
    ("sigma_mm", "f4"),
    ("scan", "u4"),
)
PLY_TYPES = {"f8": "double", "f4": "float", "u4": "uint"}


def node_measurements(node: Path) -> list[Path]:
    """Every valid measurement folder at or under ``node``, in time order; ArchiveError if none."""
    node = Path(node)
    folders = (
        [node]
        if (node / RECORD).is_file()
        else sorted((r.parent for r in node.rglob(RECORD)), key=lambda p: (p.name, str(p)))
    )
    folders = [
        f for f in folders if not f.name.startswith(".") and read_record(f)["status"] == "ok"
    ]
    if not folders:
        raise ArchiveError(f"{node}: no valid measurement at or under this folder of the archive")
    return folders


def _pose(record: dict) -> np.ndarray:
    return np.asarray(record["pose"]["T_room_head"], dtype=float)


def _write_failed(out: Path, error: Exception) -> ArchiveError:
    """The error for an export the file system would not take (a full disk, a lost share)."""
    return ArchiveError(
        f"{out}: writing the export failed ({error}); nothing was left half-written. Check that "
        f"{out.parent} has room and can be written (df -h {out.parent}), "
        "then run the same command again."
    )


def export_e57(node: Path, out: Path) -> Path:
    """Write the node's measurements to the E57 file ``out`` (ASTM E2807; not overwritten),
    written beside it and renamed into place when complete.

    One scan per measurement, its points in the head frame as measured and its pose
    ``T_room_head`` as the scan's pose (so a reader puts it in the room), colour as 8-bit sRGB
    from the CIELab (:func:`scancolour.srgb.lab_to_srgb8`). Written with pye57 (libE57Format):
    E57's paged, checksummed binary sections are not worth writing ourselves."""
    import pye57
    from pye57.libe57 import E57Exception

    out = _fresh(out)
    partial = out.with_name(out.name + ".partial.e57")
    try:
        _write_e57(node, partial, pye57)
        partial.replace(out)
    except (OSError, E57Exception) as error:
        raise _write_failed(out, error) from error
    finally:
        partial.unlink(missing_ok=True)
    return out


def _write_e57(node: Path, partial: Path, pye57: ModuleType) -> None:
    """Every measurement of ``node`` into a new E57 file at ``partial``."""
    e57 = pye57.E57(str(partial), mode="w")
    try:
        for folder in node_measurements(node):
            record, (points, lab) = (
                read_record(folder),
                read_ply_columns(folder / POINTS, POINT_NAMES, LAB_NAMES),
            )
            assert points is not None  # every scan's PLY has x, y, z; only colour may be absent
            _check_count(folder, record, len(points))
            T = _pose(record)
            x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
            rgb = (
                lab_to_srgb8(lab)
                if lab is not None
                else np.full((len(points), 3), NO_COLOUR_RGB, dtype=np.uint8)
            )
            data = {
                "cartesianX": points[:, 0].astype(np.float64),
                "cartesianY": points[:, 1].astype(np.float64),
                "cartesianZ": points[:, 2].astype(np.float64),
                "colorRed": rgb[:, 0],
                "colorGreen": rgb[:, 1],
                "colorBlue": rgb[:, 2],
            }
            e57.write_scan_raw(
                data,
                name=record["id"],
                rotation=np.array([w, x, y, z]),
                translation=T[:3, 3].copy(),
            )
    finally:
        e57.close()


def _as_bytes(values: np.ndarray, kind: str) -> np.ndarray:
    """(n, k) values as (n, k * itemsize) little-endian bytes of ``kind``."""
    values = np.ascontiguousarray(np.asarray(values).reshape(len(values), -1), dtype="<" + kind)
    return values.view(np.uint8).reshape(len(values), -1)


def _ply_rows(folder: Path, T_room_head: np.ndarray, index: int) -> np.ndarray:
    """(n, row bytes) uint8: the export's vertex rows of the measurement in ``folder``, its
    points and normals in the room frame (built as byte columns, faster than field by field;
    only the columns it needs are read)."""
    points, normals, lab, sigma_mm = read_ply_columns(
        folder / POINTS, POINT_NAMES, NORMAL_NAMES, LAB_NAMES, ("sigma_mm",)
    )
    # every scan's PLY has these fields; only colour may be absent
    assert points is not None and normals is not None and sigma_mm is not None
    room = points.astype(np.float64) @ T_room_head[:3, :3].T + T_room_head[:3, 3]
    normals = normals @ T_room_head[:3, :3].T.astype(np.float32)
    lab = lab if lab is not None else np.full((len(points), 3), np.nan, dtype=np.float32)
    columns = [
        (room, "f8"),
        (normals, "f4"),
        (lab, "f4"),
        (sigma_mm, "f4"),
        (np.full(len(points), index), "u4"),
    ]
    return np.concatenate([_as_bytes(values, kind) for values, kind in columns], axis=1)


def export_ply(node: Path, out: Path) -> Path:
    """Write the node's measurements, in the room frame, to the binary PLY ``out`` (not
    overwritten), written beside it and renamed into place when complete. The header (with
    every scan's pose) comes from the records; the points are streamed one measurement at a
    time, so memory stays at one measurement's.

    Every measurement's points in the room frame in one binary file, CIELab kept as float
    properties (with normals, the predicted sigma and the scan's index), and each scan's id and
    pose in a header comment: ``comment scan K ID T_room_head r00 r01 ... r33``."""
    out = _fresh(out)
    folders = node_measurements(node)
    records = [read_record(f) for f in folders]
    comments = [
        f"comment scan {k} {r['id']} T_room_head "
        + " ".join(repr(float(v)) for v in _pose(r).ravel())
        for k, r in enumerate(records)
    ]
    header = [
        "ply",
        "format binary_little_endian 1.0",
        "comment scancell export, room frame, mm; CIELab D65 2 deg",
        *comments,
        f"element vertex {sum(r['points'] for r in records)}",
        *[f"property {PLY_TYPES[t]} {n}" for n, t in PLY_PROPERTIES],
        "end_header",
    ]
    partial = out.with_name(out.name + ".partial")
    try:
        with open(partial, "wb") as handle:
            handle.write(("\n".join(header) + "\n").encode())
            for k, (folder, record) in enumerate(zip(folders, records, strict=True)):
                rows = _ply_rows(folder, _pose(record), k)
                _check_count(folder, record, len(rows))
                # cast: numpy declares ndarray's buffer protocol only for Python 3.12 on
                handle.write(cast("Buffer", rows))
        partial.replace(out)
    except OSError as error:
        raise _write_failed(out, error) from error
    finally:
        partial.unlink(missing_ok=True)
    return out


def read_ply_export(path: Path) -> tuple[np.ndarray, dict[int, tuple[str, np.ndarray]]]:
    """An :func:`export_ply` file: its vertex table and each scan's (id, T_room_head (4, 4))."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    count = int(next(line.split()[2] for line in header if line.startswith("element vertex")))
    poses = {}
    for line in header:
        if line.startswith("comment scan "):
            parts = line.split()
            poses[int(parts[2])] = (
                parts[3],
                np.array([float(v) for v in parts[5:21]]).reshape(4, 4),
            )
    table = np.frombuffer(data[end:], dtype=[(n, "<" + t) for n, t in PLY_PROPERTIES], count=count)
    return table, poses


def _check_count(folder: Path, record: dict, points: int) -> None:
    if points != record["points"]:
        raise ArchiveError(
            f"{folder}: {POINTS} holds {points} points, its record says {record['points']}; "
            "run `cell archive show --verify` on it"
        )


def _fresh(out: Path) -> Path:
    out = Path(out)
    if out.exists():
        raise FileExistsError(
            f"{out} already exists; exports are never overwritten. Choose another --out."
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    return out
