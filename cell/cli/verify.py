"""`cell verify --sim`: the acceptance test after VDI/VDE 2634-2 on the virtual cell."""

from __future__ import annotations

import argparse
import json
import sys

from cell.cli.options import (
    add_cell_options,
    add_head_calibration_option,
    add_json_option,
    add_section_option,
    command_parser,
    scale_of,
    site_of,
)

DESCRIPTION = """An acceptance test in the manner of VDI/VDE 2634 part 2 on the virtual cell: a
sphere (probing error form and size), a ball bar (sphere-spacing error) and a plane (flatness)
in several positions through the measurement volume, evaluated from their certified
dimensions alone; then the section scored against the virtual truth (relief RMS, outliers),
with the point spacing, the measured-to-predicted noise ratio and the HDR gain on glossy
areas. Where the head calibration does not exist the head is calibrated first and the result
saved there. Prints the figures as JSON; writes nothing else.

Exit codes: 0 done; 2 a problem to mend (the message says what)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "verify",
        help="acceptance test after VDI/VDE 2634-2 on the virtual cell",
        description=DESCRIPTION,
    )
    add_cell_options(
        parser,
        sim="use the virtual cell (it places the artefacts itself; required)",
        hardware=False,
    )
    add_section_option(parser, "section to measure and stand the artefacts before")
    add_head_calibration_option(
        parser,
        "head calibration to verify; if it does not exist, the head is "
        "calibrated first and the result saved there",
    )
    parser.add_argument(
        "--views", type=int, default=16, help="board views when calibrating first (default 16)"
    )
    add_json_option(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.backends import HardwareUnavailableError, open_virtual_cell
    from cell.calibrate.head import calibrate_head_job
    from cell.checks.verify import run_verify
    from headdriver.calibration.file import HeadCalibration

    if not args.sim:
        raise HardwareUnavailableError("verification places virtual artefacts; run it with --sim")
    site = site_of(args)
    cell = open_virtual_cell(site, scale=scale_of(args), seed=args.seed)
    with cell.devices as devices:
        if args.calibration.exists():
            calibration = HeadCalibration.load(args.calibration)
        else:
            print(
                f"{args.calibration} does not exist: calibrating the head first ({args.views} "
                f"views)",
                file=sys.stderr,
            )
            calibration = calibrate_head_job(
                devices,
                site,
                section=args.section,
                views=args.views,
                place_board=cell.stagehand.place_charuco,
            )
            cell.stagehand.remove_artefact("charuco")
            print(
                f"calibration {calibration.id} saved to {calibration.save(args.calibration)}",
                file=sys.stderr,
            )
        result = run_verify(
            devices,
            cell.stagehand,
            cell.referee,
            site,
            calibration,
            section=args.section,
            scale=scale_of(args),
        )
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if k not in ("positions", "section")}))
    else:
        print(json.dumps(result, indent=1))
    return 0
