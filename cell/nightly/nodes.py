"""The aligned nodes the nightly job writes: ``ARCHIVE/aligned/YYYYMMDD/`` mirrors the day's
tree, each aligned measurement a record like the original's with the aligned pose and the
original's points file. The originals are only read."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from cell.archive.store import POINTS, commit_measurement, read_record

FORMAT_VERSION = 1


def _link_or_copy(source: Path, destination: Path) -> None:
    try:
        os.link(source, destination)
    except OSError:
        shutil.copy2(source, destination)


def write_aligned_measurement(
    node: Path, original: Path, archive: Path, T_aligned_measured: np.ndarray, alignment: dict
) -> Path:
    """Write the aligned copy of the measurement ``original`` into ``node`` (its kind's folder
    of the aligned station, ``<platform position>/lift-<height>mm/{auto,manual}/``) and return
    it; an existing complete copy is left as it is.

    The copy's record is the original's with ``pose.T_room_head`` the aligned pose, the pose as
    measured kept as ``pose.T_room_head_as_measured``, and an ``alignment`` block (correction,
    result, the original's path and checksum). Its points are the original's file, hard-linked
    (copied where the file system cannot link), since points stay in the head frame and only
    the pose changes. The write is atomic (a hidden partial folder, renamed)."""
    record = read_record(original)
    final, partial = node / original.name, node / f".{original.name}.partial"
    if final.is_dir():
        return final
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    _link_or_copy(original / POINTS, partial / POINTS)
    measured = np.asarray(record["pose"]["T_room_head"], dtype=float)
    record["pose"] = {
        **record["pose"],
        "T_room_head": (T_aligned_measured @ measured).tolist(),
        "T_room_head_as_measured": measured.tolist(),
    }
    record["alignment"] = {
        "version": FORMAT_VERSION,
        "T_aligned_measured": np.asarray(T_aligned_measured).tolist(),
        "original": str(original.relative_to(archive)),
        "original_sha256": record["files"][POINTS]["sha256"],
        **alignment,
    }
    return commit_measurement(partial, final, record)
