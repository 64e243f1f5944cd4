"""`cell calibrate hand-eye`: the head's pose on the flange, saved beside the head calibration."""

from __future__ import annotations

import argparse
import json

from cell.backends import open_cell
from cell.site import load_site


def calibrate_hand_eye(args: argparse.Namespace) -> int:
    """Take the board views, solve, save; print the figures (with --sim also against the
    virtual truth: ``translation_error_mm``, ``rotation_error_deg``)."""
    from cell.cli import default_site
    from cell.cli_colour import head_calibration
    from cell.hand_eye_file import DEFAULT_NAME
    from cell.hand_eye_job import calibrate_hand_eye_job

    head = head_calibration(args.calibration, "the board's pose is measured through it")
    site = load_site(args.site or default_site())
    devices, truth = open_cell(site, sim=args.sim, scale=args.scale or 1.0, seed=args.seed)
    devices.connect()
    try:
        place = truth.place_charuco if truth is not None else None
        calibration = calibrate_hand_eye_job(devices, site, head, section=args.section, poses=args.poses, place_board=place)
    finally:
        devices.close()
    out = calibration.save(args.out or args.calibration.with_name(DEFAULT_NAME))
    figures = {"calibration": str(out), "id": calibration.id, "head_calibration_id": head.id}
    if truth is not None:
        from cell.sim.scoring import transform_error

        translation_mm, rotation_deg = transform_error(calibration.T_flange_head, truth.head.T_flange_head)
        figures |= {"translation_error_mm": round(translation_mm, 4), "rotation_error_deg": round(rotation_deg, 5)}
    print(json.dumps({**figures, **calibration.report}, indent=None if args.json else 1))
    return 0
