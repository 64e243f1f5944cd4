"""`cell calibrate hand-eye`: the head's pose on the flange, saved beside the head calibration."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.calibrate.hand_eye.file import DEFAULT_NAME
from cell.cli.options import (
    add_cell_options,
    add_head_calibration_option,
    add_json_option,
    add_section_option,
    command_parser,
    scale_of,
    site_of,
)

DESCRIPTION = f"""Hand-eye calibration: where the head sits on the arm's flange (T_flange_head).
The board stands where the head calibration had it; the arm takes the head through --poses
poses round it, each checked for reach, joint limits and wall clearance (a refused pose is
tried again less tilted). Pose sets that cannot determine the answer are refused with the
reason. OpenCV's five closed-form methods are cross-checked, then T_flange_head and the
board's pose are refined together over every corner's reprojection error, each arm pose free
to move within the arm's accuracy.

Writes {DEFAULT_NAME} beside the head calibration (--out to choose) and prints the figures;
with --sim also against the virtual truth (translation_error_mm, rotation_error_deg) and how
far neighbouring measurements would be apart before ICP.

Exit codes: 0 done; 2 a problem to mend (the message says what)."""


def add_parser(kinds: argparse._SubParsersAction) -> None:
    parser = command_parser(
        kinds,
        "hand-eye",
        help="the head on the arm's flange, from board views",
        description=DESCRIPTION,
    )
    add_cell_options(parser, sim="use the virtual cell (it puts the board up itself)")
    add_section_option(parser, "section in front of which the board stands")
    add_head_calibration_option(parser, "the head calibration to measure the board through")
    parser.add_argument("--poses", type=int, default=20, help="arm poses to take (default 20)")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"calibration file to write (default {DEFAULT_NAME} beside the head calibration)",
    )
    add_json_option(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Take the board views, solve, save; print the figures."""
    from cell.backends import open_cell
    from cell.calibrate.files import head_calibration
    from cell.calibrate.hand_eye.job import calibrate_hand_eye_job
    from cell.checks.neighbours import run_pose_chain_check
    from cell.pose.positioning import Station

    head = head_calibration(args.calibration, "the board's pose is measured through it")
    site = site_of(args)
    cell = open_cell(
        site, sim=args.sim, scale=scale_of(args), seed=args.seed, hardware=args.hardware
    )
    place = cell.stagehand.place_charuco if cell.stagehand is not None else None
    with cell.devices as devices:
        calibration = calibrate_hand_eye_job(
            devices, site, head, section=args.section, poses=args.poses, place_board=place
        )
        out = calibration.save(args.out or args.calibration.with_name(DEFAULT_NAME))
        figures: dict[str, object] = {
            "calibration": str(out),
            "id": calibration.id,
            "head_calibration_id": head.id,
        }
        if cell.stagehand is not None and cell.referee is not None:
            cell.stagehand.remove_artefact("charuco")
            translation_mm, rotation_deg = cell.referee.hand_eye_error(calibration.T_flange_head)
            station = Station.first_of(site, args.section)
            neighbours = run_pose_chain_check(devices, cell.referee, station, calibration)
            figures |= {
                "translation_error_mm": round(translation_mm, 4),
                "rotation_error_deg": round(rotation_deg, 5),
                **{k: v for k, v in neighbours.items() if k.startswith("pre_icp")},
            }
    print(json.dumps({**figures, **calibration.report}, indent=None if args.json else 1))
    return 0
