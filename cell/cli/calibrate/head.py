"""`cell calibrate head`: both cameras, the projector and their poses from ChArUco views."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.calibrate.files import HEAD_NAME
from cell.cli.options import add_cell_options, add_section_option, command_parser, scale_of, site_of

DESCRIPTION = f"""Calibrates the head from views of the ChArUco board: both cameras, the
projector, and the cameras' poses (on the virtual cell the board is put up automatically).
Writes a versioned calibration file with an id (--out, default {HEAD_NAME}) and prints the
reprojection RMS per device as JSON.

Exit codes: 0 done; 2 a problem to mend (too few usable views, a device fault: the message
says what)."""


def add_parser(kinds: argparse._SubParsersAction) -> None:
    parser = command_parser(
        kinds, "head", help="the head from ChArUco board views", description=DESCRIPTION
    )
    add_cell_options(parser, sim="use the virtual cell (it puts the board up itself)")
    add_section_option(parser, "section in front of which the board stands")
    parser.add_argument(
        "--views", type=int, default=16, help="board views to take (default 16; at least 6 usable)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(HEAD_NAME),
        help=f"calibration file to write (default {HEAD_NAME})",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.backends import open_cell
    from cell.calibrate.head import calibrate_head_job

    site = site_of(args)
    cell = open_cell(
        site, sim=args.sim, scale=scale_of(args), seed=args.seed, hardware=args.hardware
    )
    place = cell.stagehand.place_charuco if cell.stagehand is not None else None
    with cell.devices as devices:
        calibration = calibrate_head_job(
            devices, site, section=args.section, views=args.views, place_board=place
        )
    calibration.save(args.out)
    print(json.dumps({"calibration": str(args.out), "id": calibration.id, **calibration.report}))
    return 0
