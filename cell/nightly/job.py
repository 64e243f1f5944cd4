"""`cell align ARCHIVE --day YYYYMMDD`: the nightly alignment of a day's measurements into
``aligned/YYYYMMDD/``; interrupted, it resumes from its last finished step (:func:`align_day`).
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime
from pathlib import Path

from cell.archive.store import ArchiveError, sha256_of
from cell.nightly.inputs import StationInputs, day_inputs
from cell.nightly.output import finish_output, station_records
from cell.nightly.schedule import AlignmentCluster, align_stations
from headdriver.json_files import read_json, write_json_atomic

logger = logging.getLogger("scancell.cell")
ALIGNED = "aligned"
REPORT = "alignment.json"
INPUTS = "inputs.json"


def _inputs_record(archive: Path, stations: list[StationInputs]) -> list[dict]:
    """Every input measurement with its points' SHA-256 (hashed in threads: hashlib lets go of
    the GIL while it hashes)."""
    folders = [f for s in stations for f in s.folders]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as threads:
        digests = list(threads.map(sha256_of, [f / "points.ply" for f in folders]))
    return [
        {"measurement": str(f.relative_to(archive)), "sha256": digest}
        for f, digest in zip(folders, digests, strict=True)
    ]


def _destination(archive: Path, day: str, inputs: list[dict]) -> tuple[Path, dict | None]:
    """The revision folder to write (and the report of an existing one with these inputs)."""
    revision = 1
    while True:
        name = day if revision == 1 else f"{day}-{revision}"
        final = Path(archive) / ALIGNED / name
        if not final.is_dir():
            return final, None
        report = read_json(
            final / REPORT,
            ArchiveError,
            missing="no report: not a finished alignment (move it away and run again)",
            damaged="restore it from the backup copy",
        )
        if report.get("inputs") == inputs:
            return final, report
        revision += 1


def _work_folder(final: Path, inputs: list[dict]) -> Path:
    """The partial output folder, kept from an interrupted job with the same inputs, else new."""
    partial = final.with_name(f".{final.name}.partial")
    saved = partial / ".work" / INPUTS
    if partial.is_dir() and not (
        saved.is_file()
        and read_json(saved, ArchiveError, missing="", damaged="").get("inputs") == inputs
    ):
        shutil.rmtree(partial)
    (partial / ".work").mkdir(parents=True, exist_ok=True)
    if not saved.is_file():
        write_json_atomic(saved, {"inputs": inputs})
    return partial


def align_day(
    archive: Path,
    day: str,
    *,
    cluster: AlignmentCluster,
    export: bool = True,
    progress: Callable[[str, int, int, str], None] | None = None,
) -> dict:
    """Align ``day``'s measurements of ``archive``; the report.

    Per station (platform position and lift height), on Dask: the automatic sequence one by
    one, the pose graph's edges (in parallel), then the refinement and the manual measurements
    attached; then the stations joined into one model; then the aligned nodes written, the
    model exported (PLY and E57 with per-scan poses) and the report. The job works in a hidden
    folder ``aligned/.YYYYMMDD.partial/`` (its ``.work/`` keeps every finished step) renamed to
    ``aligned/YYYYMMDD/`` at the end: interrupted, it resumes from its last finished step; run
    again on the same measurements, it does nothing and returns the report; run on a day that
    gained measurements since, it writes the next revision (``YYYYMMDD-2``) beside the first.
    """
    started = time.monotonic()
    archive = Path(archive)
    stations = day_inputs(archive, day)
    inputs = _inputs_record(archive, stations)
    final, existing = _destination(archive, day, inputs)
    if existing is not None:
        logger.info("%s is already aligned in %s: nothing to do", day, final)
        return {**existing, "already_aligned": True}
    partial = _work_folder(final, inputs)
    results, joins, model = align_stations(stations, partial / ".work", cluster, progress=progress)
    records = station_records(stations, results, joins, model)
    report = {
        "scancell": "alignment",
        "day": day,
        "archive": str(archive),
        "output": str(final),
        "inputs": inputs,
        "aligned_utc": datetime.now(UTC).isoformat(),
        "workers": cluster.workers,
        "stations": records,
    }
    report = finish_output(
        archive,
        partial,
        final,
        report,
        export=export,
        executor=cluster.executor(),
        progress=progress,
    )
    report["duration_s"] = round(time.monotonic() - started, 1)
    write_json_atomic(partial / REPORT, report)
    shutil.rmtree(partial / ".work")
    partial.rename(final)
    return report
