"""`cell align [ARCHIVE] --day YYYYMMDD [--scheduler ADDRESS]`: the nightly alignment."""

from __future__ import annotations

import argparse
import json
import re
from datetime import UTC, datetime
from pathlib import Path

from cell.cli.options import command_parser

DESCRIPTION = """The nightly alignment of a day's measurements: per station the automatic
sequence (ICP stages: initial, main, data layer, detailed) into a pose graph, the manual
measurements attached one by one, the stations joined into one model. Runs on a local Dask
cluster, or on an existing one (--scheduler). Nothing already in the archive is modified:
writes ARCHIVE/aligned/YYYYMMDD/ (each measurement's correction and result, the station
nodes) and, unless --no-export, model.ply and model.e57. A day already aligned with the same
measurements is not done again.

Exit codes: 0 done; 2 a problem to mend (no archive, no measurements that day)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "align",
        help="align a day's measurements into new nodes and one model (the nightly job)",
        description=DESCRIPTION,
    )
    parser.add_argument(
        "archive",
        type=Path,
        nargs="?",
        default=Path("archive"),
        help="the archive's root folder (default archive)",
    )
    parser.add_argument(
        "--day", type=_day, default=None, help="the day to align, YYYYMMDD (default: today, UTC)"
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local cluster: worker processes (default 2, or 1 on one core)",
    )
    parser.add_argument(
        "--no-export",
        action="store_true",
        help="write the aligned nodes but not model.ply and model.e57",
    )
    parser.add_argument("--json", action="store_true", help="print the report as one JSON object")
    parser.set_defaults(run=run)


def _day(text: str) -> str:
    if not re.fullmatch(r"\d{8}", text):
        raise argparse.ArgumentTypeError(f"{text!r}: give the day as YYYYMMDD, e.g. 20261218")
    return text


def run(args: argparse.Namespace) -> int:
    """Run the job and print its summary (or the report with --json)."""
    from cell.nightly.job import align_day
    from cell.nightly.schedule import AlignmentCluster
    from cell.progress import StageProgress

    day = args.day or datetime.now(UTC).strftime("%Y%m%d")
    if not Path(args.archive).is_dir():
        raise FileNotFoundError(
            f"{args.archive}: no archive there (the folder `cell run` writes to)"
        )
    with AlignmentCluster(args.scheduler, workers=args.workers) as cluster:
        report = align_day(
            args.archive,
            day,
            cluster=cluster,
            export=not args.no_export,
            progress=StageProgress("align"),
        )
    print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
    return 0


def summary_lines(report: dict) -> list[str]:
    """What an operator reads at the end of the job."""
    if report.get("already_aligned"):
        return [
            f"{report['day']} was already aligned with these measurements: {report['output']} "
            f"(nothing done)"
        ]
    count = sum(len(s["measurements"]) for s in report["stations"])
    lines = [
        f"aligned {count} measurements of {report['day']} in {report['duration_s']:.0f} s on "
        f"{report['workers']} Dask worker(s) -> {report['output']}"
    ]
    for station in report["stations"]:
        lines += _station_lines(station)
    if report.get("model"):
        lines.append(f"model        {report['model']['ply']}, {report['model']['e57']}")
    return lines


def _station_lines(station: dict) -> list[str]:
    rmse = [
        m["result"]["rmse_mm"] for m in station["measurements"] if m["result"] and not m["flagged"]
    ]
    worst = f", residuals up to {1000 * max(rmse):.0f} um RMS" if rmse else ""
    join = (
        ""
        if station["join"] is None
        else f", joined ({station['join']['result']['rmse_mm'] * 1000:.0f} um)"
    )
    lines = [
        f"  {station['node']}: {station['automatic']} automatic + {station['manual']} manual, "
        f"{station['pose_graph_edges']} pose-graph edges{worst}{join}"
    ]
    for m in station["measurements"]:
        if m["flagged"]:
            kept = (
                "left where the cell put it"
                if m["left_in_place"]
                else "aligned only along what its overlaps hold"
            )
            lines.append(f"    flagged {m['id']}: {m['flagged']}; {kept}")
    return lines
