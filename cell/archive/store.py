"""The dated archive of measurements (docs/design.md, "Archive"): one folder a measurement,
holding its points and its record. A measurement is either whole or absent, and nothing written
is ever modified in place or overwritten.
"""

from __future__ import annotations

import hashlib
import json
import os
from datetime import UTC, datetime
from pathlib import Path

from headdriver.json_files import read_json
from headdriver.scan import Scan

FORMAT_NAME = "scancell-measurement"
FORMAT_VERSION = 1
RECORD = "measurement.json"
POINTS = "points.ply"
KINDS = ("auto", "manual")


class ArchiveError(ValueError):
    """An archive entry is missing, damaged or would be overwritten; the message says which and
    what to do."""


def node_path(
    root: Path, when: datetime, platform_position: str, lift_height_mm: float, kind: str
) -> Path:
    """The node a measurement of ``kind`` ("auto" or "manual") taken at ``when`` belongs to:
    ``ROOT/YYYYMMDD/<platform position>/lift-<height>mm/{auto,manual}/`` (the date in UTC)."""
    if kind not in KINDS:
        raise ValueError(f"a measurement is 'auto' or 'manual', not {kind!r}")
    return (
        Path(root)
        / when.astimezone(UTC).strftime("%Y%m%d")
        / platform_position
        / f"lift-{lift_height_mm:04.0f}mm"
        / kind
    )


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 22), b""):
            digest.update(block)
    return digest.hexdigest()


def fsync_folder(path: Path) -> None:
    descriptor = os.open(path, os.O_RDONLY)
    try:
        os.fsync(descriptor)
    finally:
        os.close(descriptor)


def write_measurement(
    root: Path,
    when: datetime,
    platform_position: str,
    lift_height_mm: float,
    kind: str,
    record: dict,
    scan: Scan | None,
) -> Path:
    """Write one measurement (``scan`` None: a failed pose, ``record`` saying why) and return
    its folder; ArchiveError if that folder exists already.

    The folder ``<node>/YYYYMMDD_HHMMSS/`` (UTC) holds ``points.ply`` (binary: x, y, z,
    normals, quality, CIELab; head frame) and ``measurement.json``, a versioned record (poses
    with their calibration ids, exposures, timings, status, the points file's size and
    SHA-256). A failed pose is recorded the same way, with status "failed", its reason and no
    points. It is written into a hidden ``.NAME.partial`` folder beside its place and renamed
    into it when complete (:func:`commit_measurement`): a crash leaves only a hidden partial
    folder, which listing ignores."""
    node = node_path(root, when, platform_position, lift_height_mm, kind)
    name = when.astimezone(UTC).strftime("%Y%m%d_%H%M%S")
    final, partial = node / name, node / f".{name}.partial"
    if final.exists():
        raise ArchiveError(
            f"{final} already exists: measurements are never overwritten "
            "(two measurements in one second?)"
        )
    node.mkdir(parents=True, exist_ok=True)
    if partial.exists():
        _clear(partial)
    else:
        partial.mkdir()
    files = {}
    if scan is not None:
        scan.save_ply(partial / POINTS)
        files[POINTS] = {
            "bytes": (partial / POINTS).stat().st_size,
            "sha256": sha256_of(partial / POINTS),
        }
    document = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "id": name,
        "taken_utc": when.astimezone(UTC).isoformat(),
        "platform_position": platform_position,
        "lift_height_mm": float(lift_height_mm),
        "kind": kind,
        "status": "ok" if scan is not None else "failed",
        "points": len(scan) if scan is not None else 0,
        "files": files,
        **record,
    }
    return commit_measurement(partial, final, document)


def commit_measurement(partial: Path, final: Path, document: dict) -> Path:
    """Write ``document`` as the record into the ``partial`` folder (its files already there),
    sync it, and rename the folder to ``final``: the measurement appears whole or not at all."""
    with open(partial / RECORD, "w") as handle:
        json.dump(document, handle, indent=1)
        handle.flush()
        os.fsync(handle.fileno())
    fsync_folder(partial)
    os.rename(partial, final)
    fsync_folder(final.parent)
    return final


def _clear(partial: Path) -> None:
    """Empty a partial folder a crash left (it never held a complete measurement)."""
    for child in partial.iterdir():
        child.unlink()


def measurements(root: Path, day: str | None = None) -> list[Path]:
    """Every complete measurement folder under ``root`` (of ``day`` YYYYMMDD), in time order."""
    days = (
        [Path(root) / day]
        if day
        else sorted(p for p in Path(root).iterdir() if p.is_dir() and p.name.isdigit())
    )
    found = [
        record.parent
        for d in days
        if d.is_dir()
        for record in d.glob(f"*/lift-*mm/*/[0-9]*_[0-9]*/{RECORD}")
    ]
    return sorted(found, key=lambda p: (p.name, str(p)))


def read_record(folder: Path) -> dict:
    """The measurement's record; ArchiveError if it is not a scancell measurement record."""
    path = Path(folder) / RECORD
    document = read_json(
        path,
        ArchiveError,
        missing="not there: this is not a measurement folder of the archive",
        damaged="restore it from the backup copy",
    )
    if document.get("format") != FORMAT_NAME or document.get("version") != FORMAT_VERSION:
        raise ArchiveError(f"{path}: not a scancell measurement record version {FORMAT_VERSION}")
    return document


def verify_measurement(folder: Path) -> dict:
    """The record, after checking every file against its recorded size and SHA-256
    (ArchiveError naming a mismatch)."""
    document = read_record(folder)
    for name, expected in document["files"].items():
        path = Path(folder) / name
        if (
            not path.is_file()
            or path.stat().st_size != expected["bytes"]
            or sha256_of(path) != expected["sha256"]
        ):
            raise ArchiveError(
                f"{path}: missing or changed since it was written (checksum mismatch); "
                "restore it from the backup copy"
            )
    return document
