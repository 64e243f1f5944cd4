"""The nightly alignment's output: per station its measurements' corrections and results
(the report's and each node's record), the aligned nodes (:mod:`cell.nightly.nodes`) and the
exported model."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from alignment.results import AlignmentResult
from alignment.station import StationAlignment
from cell.archive.export import export_e57, export_ply
from cell.nightly.inputs import StationInputs
from cell.nightly.nodes import write_aligned_measurement
from headdriver.json_files import write_json_atomic

MODEL_PLY, MODEL_E57 = "model.ply", "model.e57"


def _entry(
    folder: Path,
    kind: str,
    T_aligned: np.ndarray,
    correction: np.ndarray,
    result: AlignmentResult | None,
) -> dict:
    flagged = "" if result is None else result.flagged
    return {
        "id": folder.name,
        "kind": kind,
        "folder": str(folder),
        "T_aligned_measured": T_aligned.tolist(),
        "result": None if result is None else result.to_dict(),
        "flagged": flagged,
        "left_in_place": bool(flagged) and np.allclose(correction, np.eye(4)),
    }


def station_records(
    stations: list[StationInputs],
    results: list[StationAlignment],
    joins: list[dict | None],
    model: dict[str, np.ndarray] | None = None,
) -> list[dict]:
    """Per station: its node, edges, join and every measurement's correction
    ``T_aligned_measured`` (its correction in the model's graph, ``model`` by folder, where
    it took part; else the station's join times its own correction) and result."""
    records, model = [], model or {}
    for station, result, join in zip(stations, results, joins, strict=True):
        T_station = np.eye(4) if join is None else np.asarray(join["T_model_station"])
        kinds = ["auto"] * len(station.auto) + ["manual"] * len(station.manual)
        entries = [
            _entry(f, kind, model.get(str(f), T_station @ T), T, r)
            for f, kind, T, r in zip(
                station.folders, kinds, result.corrections, result.results, strict=True
            )
        ]
        records.append(
            {
                "node": station.key,
                "automatic": len(station.auto),
                "manual": len(station.manual),
                "pose_graph_edges": result.edges,
                "join": join,
                "flagged": sum(bool(e["flagged"]) for e in entries),
                "left_in_place": sum(e["left_in_place"] for e in entries),
                "measurements": entries,
            }
        )
    return records


def _write_nodes(
    archive: Path, partial: Path, report: dict, progress: Callable[[str, int, int, str], None]
) -> None:
    """Every measurement of ``report`` aligned into its station's node in ``partial``
    (:func:`cell.nightly.nodes.write_aligned_measurement`), and each node's ``node.json`` (its
    station's record without the measurements)."""
    entries = [(station, e) for station in report["stations"] for e in station["measurements"]]
    for k, (station, entry) in enumerate(entries, start=1):
        node = partial / station["node"] / entry["kind"]
        node.mkdir(parents=True, exist_ok=True)
        write_aligned_measurement(
            node,
            Path(entry["folder"]),
            archive,
            np.asarray(entry["T_aligned_measured"]),
            {"result": entry["result"], "flagged": entry["flagged"], "job": report["aligned_utc"]},
        )
        progress("write", k, len(entries), entry["id"])
    for station in report["stations"]:
        write_json_atomic(
            partial / station["node"] / "node.json",
            {key: value for key, value in station.items() if key != "measurements"},
        )


def finish_output(
    archive: Path,
    partial: Path,
    final: Path,
    report: dict,
    *,
    export: bool,
    executor: Executor | None = None,
    progress: Callable[[str, int, int, str], None] | None = None,
) -> dict:
    """Write the aligned nodes into ``partial`` and, with ``export``, the model (paths as they
    will be once ``partial`` is renamed to ``final``), both files at once on ``executor`` (the
    job's Dask workers; default two threads here); the report with the model's paths."""
    say = progress or (lambda *args: None)
    _write_nodes(archive, partial, report, say)
    if not export:
        return {**report, "model": None}
    for name in (MODEL_PLY, MODEL_E57):
        (partial / name).unlink(missing_ok=True)  # a resumed job exports afresh
    say("export", 0, 2, f"{MODEL_PLY} and {MODEL_E57}")
    with ThreadPoolExecutor(max_workers=2) as threads:
        # two workers write the two files faster than two threads here, which share the GIL
        # (bench/align.py measures export_s)
        pool = executor or threads
        writing = {
            pool.submit(export_ply, partial, partial / MODEL_PLY): MODEL_PLY,
            pool.submit(export_e57, partial, partial / MODEL_E57): MODEL_E57,
        }
        for k, future in enumerate(as_completed(writing), start=1):
            future.result()
            say("export", k, 2, writing[future])
    return {**report, "model": {"ply": str(final / MODEL_PLY), "e57": str(final / MODEL_E57)}}
