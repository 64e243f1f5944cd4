"""`cell colour-check --sim`: the colour pipeline against colours it was not fitted on."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cell.cli.options import (
    add_cell_options,
    add_head_calibration_option,
    add_json_option,
    add_section_option,
    command_parser,
    scale_of,
    site_of,
)

DESCRIPTION = """The colour pipeline against colours it was not fitted on (virtual cell; at full
resolution unless --scale is given). The 99 CIE 2017 colour-fidelity samples are put up as two
tilted charts and measured through the whole pipeline; each patch's median CIELab is compared
with its reference (heldout_mean_de2000, heldout_max_de2000); floor_mean_de2000 is the best
3x3 per light fitted on those patches themselves. On the section it also measures glossy
points under a highlight (specular_mean_de2000) and the same surface points in two
overlapping measurements (consistency_median_de2000). Without a colour calibration it
calibrates colour first and saves it. Prints the figures as JSON; writes nothing else.

Exit codes: 0 done; 2 a problem to mend (the message says what)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "colour-check",
        help="the colour pipeline against colours it was not fitted on (virtual cell)",
        description=DESCRIPTION,
    )
    add_cell_options(
        parser, sim="use the virtual cell (it puts the charts up itself; required)", hardware=False
    )
    add_section_option(parser, "section to measure and put the charts up before")
    add_head_calibration_option(parser, "head calibration")
    parser.add_argument(
        "--colour-calibration",
        type=Path,
        default=None,
        help="colour calibration (default colour-calibration.json beside the head calibration; "
        "if it does not exist, colour is calibrated first and saved there)",
    )
    add_json_option(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Held-out colours, the floor, highlights and consistency."""
    from cell.backends import HardwareUnavailableError, open_virtual_cell
    from cell.calibrate.colour import calibrate_colour_job
    from cell.calibrate.files import colour_beside, hand_eye_beside, head_calibration
    from cell.checks.colour import run_colour_check
    from scancolour.calibration_file import ColourCalibration

    if not args.sim:
        raise HardwareUnavailableError("the colour check puts virtual charts up; run it with --sim")
    head = head_calibration(args.calibration)
    site = site_of(args)
    cell = open_virtual_cell(site, scale=scale_of(args), seed=args.seed)
    colour_file = args.colour_calibration or colour_beside(args.calibration)
    hand_eye = hand_eye_beside(args.calibration)
    with cell.devices as devices:
        if colour_file.is_file():
            calibration = ColourCalibration.load(colour_file)
        else:
            print(f"{colour_file} does not exist: calibrating colour first", file=sys.stderr)
            calibration = calibrate_colour_job(
                devices,
                site,
                head,
                section=args.section,
                place_chart=cell.stagehand.place_colour_chart,
                hand_eye=hand_eye,
            )
            cell.stagehand.remove_artefact(calibration.chart)
            calibration.save(colour_file)
        result = run_colour_check(
            devices,
            cell.stagehand,
            cell.referee,
            site,
            head,
            calibration,
            section=args.section,
            hand_eye=hand_eye,
        )
    print(json.dumps({"scale": scale_of(args), **result}, indent=None if args.json else 1))
    return 0
