"""`cell demo`: the main job on the virtual cell, ending in report.json."""

from __future__ import annotations

import argparse
from pathlib import Path

from cell.cli.options import add_cell_options, command_parser
from cell.site.parse import default_site_path

DEMO_SCALE = 0.25
DESCRIPTION = """The main job on the virtual cell, stage by stage: calibrate the head (ChArUco
board), the head on the flange (hand-eye) and colour (ColorChecker); take, check and decode
one measurement and colour its points; the colour check; a run of the demo section's first
station (25 automatic poses and manual ones for the holes); the nightly alignment of that day.

Writes into --out: report.json (every stage's figures; those against the virtual truth are
named virtual_cell_*), the three calibration files, captures/, scans/ and archive/ (the run,
and archive/aligned/ with the day's model).

Exit codes: 0 done; 2 a problem to mend (the message says what)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "demo",
        help="the main job on the virtual cell, ending in report.json",
        description=DESCRIPTION,
    )
    add_cell_options(parser, sim=None, scale_default=DEMO_SCALE)
    parser.add_argument(
        "--out", type=Path, default=Path("demo-output"), help="output folder (default demo-output)"
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.demo.job import run_demo
    from cell.demo.summary import summary_lines

    report = run_demo(
        args.site or default_site_path(), args.out, scale=args.scale or DEMO_SCALE, seed=args.seed
    )
    print("\n".join(summary_lines(report)))
    return 0
