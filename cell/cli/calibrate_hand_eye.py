"""`cell calibrate hand-eye`: the head's pose on the flange, saved beside the head calibration."""

from __future__ import annotations

import argparse
import json

from cell.backends import open_cell
from cell.site.parse import load_site


def calibrate_hand_eye(args: argparse.Namespace) -> int:
    """Take the board views, solve, save; print the figures (with --sim also against the
    virtual truth: ``translation_error_mm``, ``rotation_error_deg``)."""
    from cell.cli.main import default_site
    from cell.cli.colour import head_calibration
    from cell.calibrate.hand_eye.file import DEFAULT_NAME
    from cell.calibrate.hand_eye.job import calibrate_hand_eye_job

    head = head_calibration(args.calibration, "the board's pose is measured through it")
    site = load_site(args.site or default_site())
    devices, truth = open_cell(site, sim=args.sim, scale=args.scale or 1.0, seed=args.seed)
    devices.connect()
    try:
        place = truth.place_charuco if truth is not None else None
        calibration = calibrate_hand_eye_job(devices, site, head, section=args.section, poses=args.poses, place_board=place)
        out = calibration.save(args.out or args.calibration.with_name(DEFAULT_NAME))
        figures = {"calibration": str(out), "id": calibration.id, "head_calibration_id": head.id}
        if truth is not None:
            figures |= _against_truth(devices, truth, site, args.section, calibration)
    finally:
        devices.close()
    print(json.dumps({**figures, **calibration.report}, indent=None if args.json else 1))
    return 0


def _against_truth(devices, truth, site, section: str, calibration) -> dict:  # type: ignore[no-untyped-def]
    """The virtual cell's figures: the error against the head as mounted, and how far
    neighbouring measurements would be apart before ICP (cell.checks.neighbours)."""
    from cell.checks.neighbours import run_pose_chain_check
    from cell.pose.positioning import Station

    truth.remove_artefact("charuco")
    translation_mm, rotation_deg = truth.hand_eye_error(calibration.T_flange_head)
    neighbours = run_pose_chain_check(devices, truth, Station.first_of(site, section), calibration)
    return {"translation_error_mm": round(translation_mm, 4), "rotation_error_deg": round(rotation_deg, 5),
            **{k: v for k, v in neighbours.items() if k.startswith("pre_icp")}}
