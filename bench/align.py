"""Benchmark: the nightly alignment of one station's 25 measurements of about 1 M points each
(issue 7: 60 s or less on 2 cores), with one and with two Dask workers in the same run.

The measurements are taken first (not timed) on the virtual cell: the demo section's first
station (P1, lift 700 mm) at ``--scale`` (0.3 gives about a million valid points a
measurement), 25 automatic poses, through the virtual head's own calibration and its true
hand-eye pose, so that the poses are off by the arm's own error only. Then `cell align`'s
job (:func:`cell.nightly.job.align_day`, export included) runs on two hard-linked copies of
that archive, once with a local cluster of one worker and once with two. ``align_s`` is the
default (two workers), ``export_s`` the part of it spent writing model.ply and model.e57;
``rms_after_mm`` is how far apart overlapping measurements put the
same surface after alignment against the virtual truth (``rms_before_mm`` before), split
into along the surface's normal and along the surface (``rms_after_off_surface_mm``,
``rms_after_along_surface_mm``), the true poses carried to the head frame of the
calibration the measurements were taken with (``head_datum_mm``, ``head_datum_deg``: the
virtual head's own, so nearly nil; :func:`cell.sim.scoring.alignment.head_datum`). Prints
one JSON line. ``--stations P1:700 P1:1300`` measures both lift heights of P1 instead: a day
of two stations, the second joined onto the first from where it was believed (the platform
stayed); ``--stations P1:700 P2:700`` adds a second platform position P2, 300 mm further along
the wall (the bench's own, not in the site file), whose entered position is off by the
platform's centimetres: joined by the plane search. The pairs across stations are also
scored apart (``rms_across_stations_before_mm``, ``rms_across_stations_after_mm``,
``pairs_across_stations``). ``--workers 2`` times only the two-worker run (for studies;
``align_1_worker_s`` is then null).

    .venv/bin/python bench/align.py [--scale 0.3] [--keep DIR] [--stations P1:700 [P1:1300 |
    P2:700]] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from cell.calibrate.colour import calibrate_colour_job
from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.measure.capture import settings_for
from cell.nightly.job import align_day
from cell.nightly.schedule import AlignmentCluster
from cell.run.engine import RunHooks
from cell.run.measurement import Processing
from cell.run.session import RunSession
from cell.sim.scoring.alignment import score_alignment
from cell.sim.stagehand import VirtualStagehand
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.model import Site
from cell.site.parse import load_site
from headdriver.calibration.file import HeadCalibration

from record import publish

SITE = Path(__file__).resolve().parents[1] / "sites" / "demo-cabinet.toml"
SECTION = "north-panel-A"
SECOND_POSITION_ALONG_MM = 300.0


def with_second_position(site: Site) -> Site:
    """``site`` with a platform position P2 in the section, 300 mm along the wall from P1."""
    wall, section = site.section(SECTION)
    first = section.platform_positions[0]
    second = replace(first, name="P2", along_mm=first.along_mm + SECOND_POSITION_ALONG_MM)
    sections = tuple(
        replace(s, platform_positions=(first, second)) if s.name == SECTION else s
        for s in wall.sections
    )
    return replace(
        site,
        walls=tuple(
            replace(w, sections=sections) if w.name == wall.name else w for w in site.walls
        ),
    )


def measure(
    archive: Path, scale: float, seed: int, stations: list[tuple[str, float]]
) -> tuple[dict[str, list], object]:
    """Take the automatic measurements the plan gives each of ``stations`` ((platform
    position, lift height mm): 25 each, or 12 each where P1 and P2 share the section) into
    ``archive``; the heads' true poses by id, and the section's true surface."""
    site = load_site(SITE)
    site = with_second_position(site) if any(name == "P2" for name, _ in stations) else site
    devices, truth = build_virtual_cell(site, scale=scale, seed=seed)
    head = HeadCalibration(
        "virtual-truth",
        truth.head.cameras,
        truth.head.T_head_cams,
        truth.head.projector,
        camera_serials=tuple(truth.head.serials),
    )
    hand_eye = HandEyeCalibration.new(
        truth.head.T_flange_head, head.id, np.eye(4), {"source": "virtual truth"}
    )
    true_poses: dict[str, list] = {}
    with devices:
        colour = calibrate_colour_job(
            devices,
            site,
            head,
            section=SECTION,
            place_chart=VirtualStagehand(truth).place_colour_chart,
            hand_eye=hand_eye,
        )
        VirtualStagehand(truth).remove_artefact(colour.chart)
        session = RunSession.start(
            site, SECTION, archive, hand_eye, new=True, stations=stations, fill_holes=0
        )
        hooks = RunHooks(
            confirm_platform=lambda name, where: True,
            after_pose=lambda pose, folder, record: true_poses.__setitem__(
                folder.name, truth.rig_pose().T_room_head.tolist()
            ),
        )
        session.execute_on(devices, Processing(head, colour, hand_eye, settings_for(site)), hooks)
    return true_poses, truth.room.sections[SECTION]


def timed_alignment(
    archive: Path, copy: Path, workers: int
) -> tuple[float, dict, dict[str, float]]:
    """Seconds for the whole job on a hard-linked copy of ``archive`` with ``workers`` workers
    (cluster start included), its report, and the seconds from the start to where each of its
    stages (prepare, align, write, export) began."""
    subprocess.run(["cp", "-al", str(archive), str(copy)], check=True)
    day = next(p.name for p in copy.iterdir() if p.name.isdigit())
    started, stage_starts = time.perf_counter(), {}

    def note(stage: str, done: int, total: int, text: str) -> None:
        stage_starts.setdefault(stage, time.perf_counter() - started)

    with AlignmentCluster(workers=workers) as cluster:
        report = align_day(copy, day, cluster=cluster, progress=note)
    return time.perf_counter() - started, report, stage_starts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=0.3)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument(
        "--keep", type=Path, default=None, help="keep the archives in this new folder"
    )
    parser.add_argument(
        "--stations",
        type=_station,
        nargs="+",
        default=[("P1", 700.0)],
        help="stations to measure, POSITION:LIFT_MM (P1 or P2, 700 or 1300); two make a day of two "
        "stations, joined",
    )
    parser.add_argument(
        "--workers",
        type=int,
        nargs="+",
        choices=(1, 2),
        default=[1, 2],
        help="the worker counts to time",
    )
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench-align-")) if args.keep is None else args.keep
    folder.mkdir(parents=True, exist_ok=True)
    try:
        true_poses, surface = measure(folder / "archive", args.scale, args.seed, args.stations)
        (folder / "virtual-truth.json").write_text(
            json.dumps(true_poses)
        )  # for studies on a kept archive
        one_s = (
            timed_alignment(folder / "archive", folder / "one-worker", 1)[0]
            if 1 in args.workers
            else None
        )
        two_s, report, stage_starts = timed_alignment(folder / "archive", folder / "two-workers", 2)
        figures = score_alignment(report, true_poses, surface)
        points = [m for s in report["stations"] for m in s["measurements"]]
        publish(
            _result_name(args),
            {
                "align_s": round(two_s, 1),
                "align_1_worker_s": None if one_s is None else round(one_s, 1),
                "align_2_workers_s": round(two_s, 1),
                "rms_after_mm": figures["rms_after_mm"],
                "rms_before_mm": figures["rms_before_mm"],
                "pairs": figures["pairs"],
                "rms_after_off_surface_mm": figures["rms_after_off_surface_mm"],
                "rms_after_along_surface_mm": figures["rms_after_along_surface_mm"],
                "head_datum_mm": figures["head_datum_mm"],
                "head_datum_deg": figures["head_datum_deg"],
                "export_s": round(two_s - stage_starts.get("export", two_s), 1),
                "measurements": len(points),
                "flagged": sum(bool(m["flagged"]) for m in points),
                "left_in_place": sum(m["left_in_place"] for m in points),
                "points_per_measurement": _mean_points(folder / "archive"),
                "scale": args.scale,
                "stations": len(report["stations"]),
                "joins_flagged": sum(
                    bool(s["join"] and s["join"]["result"]["flagged"]) for s in report["stations"]
                ),
                **{k: v for k, v in figures.items() if "across_stations" in k},
            },
            scale=args.scale,
        )
    finally:
        if args.keep is None:
            shutil.rmtree(folder, ignore_errors=True)


def _result_name(args: argparse.Namespace) -> str:
    """align, or align-seedN-... where the day measured is not the default one."""
    parts = ["align"]
    parts += [f"seed{args.seed}"] if args.seed != 7 else []
    parts += [f"scale{args.scale:g}"] if args.scale != 0.3 else []
    parts += (
        ["-".join(f"{name}_{lift:.0f}" for name, lift in args.stations)]
        if args.stations != [("P1", 700.0)]
        else []
    )
    return "-".join(parts)


def _station(text: str) -> tuple[str, float]:
    name, _, lift = text.partition(":")
    if name not in ("P1", "P2") or lift not in ("700", "1300"):
        raise argparse.ArgumentTypeError(
            f"{text!r}: a station is P1 or P2, a colon, and a lift height of 700 or 1300 (e.g. "
            f"P1:700)"
        )
    return name, float(lift)


def _mean_points(archive: Path) -> int:
    from cell.archive.store import measurements, read_record

    counts = [read_record(f)["points"] for f in measurements(archive)]
    return int(np.mean(counts)) if counts else 0


if __name__ == "__main__":
    main()
