"""`cell calibrate head|hand-eye|colour`: the three calibrations, each its own subcommand."""

from __future__ import annotations

import argparse

from cell.cli.calibrate import colour, hand_eye, head


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = commands.add_parser(
        "calibrate",
        help="calibrate the head (ChArUco board), the head on the arm (hand-eye, the same board) "
        "or colour (ColorChecker)",
        description="The head first, then hand-eye and colour through it. `cell calibrate WHAT "
        "--help` for each.",
    )
    kinds = parser.add_subparsers(dest="what", required=True, metavar="WHAT")
    for kind in (head, hand_eye, colour):
        kind.add_parser(kinds)
