"""`cell capture`: take one raw capture and write it to a folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from cell.cli.options import add_cell_options, add_section_option, command_parser, scale_of, site_of

DESCRIPTION = """Sets the cell up at the section's first station, faces the spot (--at, else the
section's centre) and takes one full measurement: the fringe sequence at every exposure, then
the colour images. Writes the raw capture (16-bit PNG frames and capture.json with checksums
and the pose record) into --out, which must not exist, and prints the folder.

Exit codes: 0 done; 2 a problem to mend (the message says what)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "capture",
        help="take one raw capture and write it to a folder",
        description=DESCRIPTION,
    )
    add_cell_options(parser)
    parser.add_argument(
        "--out", type=Path, required=True, help="new folder for the capture (must not exist)"
    )
    add_section_option(parser, "section of the site to face")
    parser.add_argument(
        "--at",
        type=float,
        nargs=2,
        metavar=("U_MM", "V_MM"),
        help="spot in section coordinates (default: centre)",
    )
    parser.add_argument(
        "--hand-eye",
        type=Path,
        default=None,
        help="hand-eye calibration for aiming and the pose record (default "
        "hand-eye-calibration.json "
        "if it exists, else the nominal head design, said in the record)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.backends import open_cell
    from cell.calibrate.files import hand_eye_calibration
    from cell.measure.capture import CaptureRequest, take_capture

    site = site_of(args)
    hand_eye = hand_eye_calibration(args.hand_eye)
    u, v = args.at if args.at else (None, None)
    request = CaptureRequest(args.section, u, v, args.out)
    source = "virtual" if args.sim else "hardware"
    with open_cell(
        site, sim=args.sim, scale=scale_of(args), seed=args.seed, hardware=args.hardware
    ).devices as devices:
        _, folder = take_capture(devices, site, request, source=source, hand_eye=hand_eye)
    print(folder)
    return 0
