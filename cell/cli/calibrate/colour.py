"""`cell calibrate colour`: the 12 camera-light colour models from the ColorChecker."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.calibrate.files import COLOUR_NAME
from cell.cli.options import (
    add_cell_options,
    add_head_calibration_option,
    add_section_option,
    command_parser,
    scale_of,
    site_of,
)

DESCRIPTION = f"""Colour calibration. The head faces the spot in front of the section and a
ColorChecker is put up before it (on the virtual cell automatically; on hardware the operator
mounts it by the laser pointers). One measurement gives the chart's plane; each patch's camera
RGB is corrected pixel by pixel for the light it received; for each of the 12 camera-light
pairs a model form is chosen by leave-one-out dE2000. The lights are placed with the hand-eye
calibration beside the head calibration, where there is one (else the nominal design, said on
stderr).

Writes {COLOUR_NAME} beside the head calibration (--out to choose): the models, their patch
data and the report per pair, which it also prints.

Exit codes: 0 done; 2 a problem to mend (no head calibration, the chart not found: the
message says what)."""


def add_parser(kinds: argparse._SubParsersAction) -> None:
    parser = command_parser(
        kinds, "colour", help="the colour models from a ColorChecker", description=DESCRIPTION
    )
    add_cell_options(parser, sim="use the virtual cell (it puts the chart up itself)")
    add_section_option(parser, "section in front of which the chart stands")
    add_head_calibration_option(parser, "the head calibration to measure through")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"calibration file to write (default {COLOUR_NAME} beside the head calibration)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Measure the ColorChecker, fit the 12 models, save them."""
    from cell.backends import open_cell
    from cell.calibrate.colour import calibrate_colour_job, pair_summary
    from cell.calibrate.files import colour_beside, hand_eye_beside, head_calibration

    head = head_calibration(args.calibration)
    site = site_of(args)
    cell = open_cell(
        site, sim=args.sim, scale=scale_of(args), seed=args.seed, hardware=args.hardware
    )
    with cell.devices as devices:
        place = cell.stagehand.place_colour_chart if cell.stagehand is not None else None
        calibration = calibrate_colour_job(
            devices,
            site,
            head,
            section=args.section,
            place_chart=place,
            hand_eye=hand_eye_beside(args.calibration),
        )
    out = args.out or colour_beside(args.calibration)
    calibration.save(out)
    summary = {
        "calibration": str(out),
        "id": calibration.id,
        "head_calibration_id": head.id,
        "pairs": pair_summary(calibration),
    }
    print(json.dumps(summary, indent=1))
    return 0
