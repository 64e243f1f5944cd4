"""Study: how close the alignment's own optimum lies to the virtual truth, on a kept bench day.

Runs on what ``bench/align.py --keep DIR`` kept (one station): the station's pose-graph
edges are computed twice, once from where the cell put the measurements (as the nightly job
does) and once from where they truly were, and the pose graph is solved over each. Where
the second leaves as much error as the first, what is left is in the edges' optimum (the
measurements and the estimators), not in where they start or how they converge. It also
registers, within each flat measurement, camera 1's points onto camera 0's by the data layer
(the truth: no motion at all), a measure of how far the texture feature differs between two
views of the same surface. Prints one JSON line (mm):

``rms_from_cell_mm`` and ``rms_from_truth_mm`` (with ``_off_surface`` and ``_along_surface``
parts), ``held_edges_median_mm`` (from the truth, the edges the geometry alone placed, holding
at least five of the six motions), ``texture_edges_along_mm`` (from the truth, RMS along the surface
of the edges the
data layer placed), ``camera_split_along_mm`` (per flat measurement).

    .venv/bin/python bench/align_floor.py DIR
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from alignment import tolerances as tol
from alignment.cloud import Cloud
from alignment.icp import align
from alignment.station import graph_corrections, graph_pairs_of
from cell.archive.store import POINTS, measurements, read_record
from cell.nightly import tasks as align_tasks
from cell.nightly.inputs import measurement_cloud
from cell.sim.scoring.alignment import (
    overlap_errors_by_direction_mm,
    overlap_registration_errors_mm,
    scored_sample,
)
from headdriver.scan import Scan

from record import publish


def _rms(values: list[float] | np.ndarray) -> float:
    return round(float(np.sqrt(np.mean(np.square(values)))), 4) if len(values) else float("nan")


def _apart_mm(T_estimate: np.ndarray, T_true: np.ndarray, source: Cloud) -> tuple[float, float]:
    """(RMS off the surface, RMS along it) between where ``T_estimate`` and ``T_true`` (4, 4) put
    ``source``'s points."""
    sample = np.random.default_rng(0).choice(
        len(source.points), min(3000, len(source.points)), replace=False
    )
    points, normals = source.points[sample], source.normals[sample]
    apart = points @ (T_estimate[:3, :3] - T_true[:3, :3]).T + (T_estimate[:3, 3] - T_true[:3, 3])
    off = np.sum(apart * normals, axis=1)
    return float(np.sqrt(np.mean(off**2))), float(
        np.sqrt(np.mean(np.sum((apart - off[:, None] * normals) ** 2, axis=1)))
    )


def _score(
    folders: list[Path],
    believed: list[np.ndarray],
    true: list[np.ndarray],
    corrections: list[np.ndarray],
) -> dict[str, float]:
    """The registration error of ``corrections`` (4, 4 each) over overlapping pairs, and its
    parts."""
    samples = [scored_sample(folder) for folder in folders]
    points, normals = [p for p, _ in samples], [n for _, n in samples]
    off, along = overlap_errors_by_direction_mm(points, normals, believed, true, corrections)
    return {
        "": _rms(overlap_registration_errors_mm(points, believed, true, corrections)),
        "_off_surface": _rms(off),
        "_along_surface": _rms(along),
    }


def _camera_split_mm(folder: Path) -> float | None:
    """Camera 1's points registered onto camera 0's by the data layer: how far (RMS along the
    surface) they end from where they are (None where the measurement is not flat)."""
    cloud, _ = measurement_cloud(folder)
    scan = Scan.load_ply(folder / POINTS)
    camera = scan.camera[np.isfinite(scan.normals).all(axis=1)]
    parts = [
        Cloud(
            cloud.points[camera == k],
            cloud.normals[camera == k],
            cloud.feature[camera == k],
            cloud.spacing_mm,
        )
        for k in (1, 0)
    ]
    result = align(*parts, data_layer=True)
    if result.stage != "data_layer" or result.stages[-1].weak_directions < 3:
        return None
    return round(_apart_mm(result.T_target_source, np.eye(4), parts[0])[1], 4)


def study(kept: Path, work: Path) -> dict:
    truth = json.loads((kept / "virtual-truth.json").read_text())
    folders = [
        f
        for f in measurements(kept / "archive")
        if read_record(f)["kind"] == "auto" and f.name in truth
    ]
    believed = [np.asarray(read_record(f)["pose"]["T_room_head"], dtype=float) for f in folders]
    true = [np.asarray(truth[f.name], dtype=float) for f in folders]
    to_true = [
        t @ np.linalg.inv(b) for t, b in zip(true, believed, strict=True)
    ]  # believed room frame -> true room frame
    pairs = graph_pairs_of([align_tasks.prepare_task(str(f), str(work)) for f in folders])
    auto = [align_tasks.thinned_of(str(f), str(work)).finest for f in folders]
    figures, held, texture, edges = {}, [], [], {}
    for start, corrections in (("cell", [np.eye(4)] * len(folders)), ("truth", to_true)):
        edges[start] = [
            e
            for e in (
                align_tasks.edge_task(
                    str(folders[i]),
                    str(folders[j]),
                    str(work),
                    i,
                    j,
                    corrections[i],
                    corrections[j],
                )
                for i, j in pairs
            )
            if e is not None
        ]
        scored = _score(folders, believed, true, list(graph_corrections(auto, edges[start])))
        figures.update({f"rms_from_{start}{part}_mm": value for part, value in scored.items()})
    for edge in edges["truth"]:
        off, along = _apart_mm(
            edge.T_j_i, np.linalg.inv(to_true[edge.j]) @ to_true[edge.i], auto[edge.i]
        )
        if (
            edge.result is not None
            and edge.result.stage == "detailed"
            and edge.result.stages[-1].weak_directions <= tol.MAX_WEAK_DIRECTIONS
        ):
            held.append(float(np.hypot(off, along)))
        elif edge.result is not None and edge.result.stage == "data_layer":
            texture.append(along)
    split = [s for s in (_camera_split_mm(f) for f in folders) if s is not None]
    return {
        **figures,
        "held_edges_median_mm": round(float(np.median(held)), 4) if held else None,
        "held_edges": len(held),
        "texture_edges_along_mm": _rms(texture),
        "texture_edges": len(texture),
        "camera_split_along_mm": split,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "kept", type=Path, help="a folder bench/align.py --keep wrote (one station)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="align-floor-") as work:
        publish("align_floor", study(args.kept, Path(work)))


if __name__ == "__main__":
    main()
