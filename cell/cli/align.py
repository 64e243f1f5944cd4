"""`cell align [ARCHIVE] --day YYYYMMDD [--scheduler ADDRESS]`: the nightly alignment."""

from __future__ import annotations

import argparse
import json
import re
from datetime import datetime, timezone
from pathlib import Path

from cell.progress import ProgressLine


def add_align_parser(commands) -> None:  # type: ignore[no-untyped-def]
    align = commands.add_parser("align", help="align a day's measurements into new nodes and one model (the nightly job)")
    align.add_argument("archive", type=Path, nargs="?", default=Path("archive"), help="the archive's root folder (default archive)")
    align.add_argument("--day", type=_day, default=None, help="the day to align, YYYYMMDD (default: today, UTC)")
    align.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a local cluster on this machine)")
    align.add_argument("--workers", type=int, default=None, help="local cluster: worker processes (default 2, or 1 on one core)")
    align.add_argument("--no-export", action="store_true", help="write the aligned nodes but not model.ply and model.e57")
    align.add_argument("--json", action="store_true", help="print the report as one JSON object")


def _day(text: str) -> str:
    if not re.fullmatch(r"\d{8}", text):
        raise argparse.ArgumentTypeError(f"{text!r}: give the day as YYYYMMDD, e.g. 20261218")
    return text


class AlignProgress:
    """One progress line per stage of the job."""

    def __init__(self) -> None:
        self.lines: dict[str, ProgressLine] = {}

    def __call__(self, stage: str, done: int, total: int, label: str) -> None:
        self.lines.setdefault(stage, ProgressLine(f"align {stage}"))(done, total, label)


def summary(report: dict) -> list[str]:
    """What an operator reads at the end of the job."""
    if report.get("already_aligned"):
        return [f"{report['day']} was already aligned with these measurements: {report['output']} (nothing done)"]
    lines = [f"aligned {sum(len(s['measurements']) for s in report['stations'])} measurements of {report['day']} in "
             f"{report['duration_s']:.0f} s on {report['workers']} Dask worker(s) -> {report['output']}"]
    for station in report["stations"]:
        rmse = [m["result"]["rmse_mm"] for m in station["measurements"] if m["result"] and not m["flagged"]]
        worst = f", residuals up to {1000 * max(rmse):.0f} um RMS" if rmse else ""
        join = "" if station["join"] is None else f", joined ({station['join']['result']['rmse_mm'] * 1000:.0f} um)"
        lines.append(f"  {station['node']}: {station['automatic']} automatic + {station['manual']} manual, "
                     f"{station['pose_graph_edges']} pose-graph edges{worst}{join}")
        lines += [f"    flagged {m['id']}: {m['flagged']}; " + ("left where the cell put it" if m["left_in_place"] else
                  "aligned only along what its overlaps hold") for m in station["measurements"] if m["flagged"]]
    if report.get("model"):
        lines.append(f"model        {report['model']['ply']}, {report['model']['e57']}")
    return lines


def align(args: argparse.Namespace) -> int:
    """Run the job and print its summary (or the report with --json)."""
    from cell.nightly.job import align_day
    from cell.nightly.schedule import AlignmentCluster

    day = args.day or datetime.now(timezone.utc).strftime("%Y%m%d")
    if not Path(args.archive).is_dir():
        raise FileNotFoundError(f"{args.archive}: no archive there (the folder `cell run` writes to)")
    with AlignmentCluster(args.scheduler, workers=args.workers) as cluster:
        report = align_day(args.archive, day, cluster=cluster, export=not args.no_export, progress=AlignProgress())
    print(json.dumps(report) if args.json else "\n".join(summary(report)))
    return 0
