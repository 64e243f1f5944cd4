"""The colour commands of `cell`: `calibrate colour` and `colour-check`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cell.backends import open_cell
from cell.site.parse import load_site
from headdriver.calibration import CalibrationFileError, HeadCalibration


def head_calibration(path: Path, why: str = "colour is measured through it") -> HeadCalibration:
    """The head calibration at ``path``; CalibrationFileError saying how to make one if there is none."""
    if not path.is_file():
        raise CalibrationFileError(f"{path}: no head calibration there; {why}. "
                                   "Run `cell calibrate head` first (with --sim on the virtual cell), or pass --calibration FILE")
    return HeadCalibration.load(path)


def hand_eye_beside(head_path: Path):  # type: ignore[no-untyped-def]
    """hand-eye-calibration.json beside the head calibration, if it is there (else None: the
    nominal design, said on stderr)."""
    from cell.cli.main import hand_eye_calibration
    from cell.calibrate.hand_eye.file import DEFAULT_NAME

    return hand_eye_calibration(None, head_path.with_name(DEFAULT_NAME))


def pair_summary(calibration) -> list[dict]:  # type: ignore[no-untyped-def]
    """Per camera-light pair: the selected form, training and leave-one-out dE2000."""
    out = []
    for pair in calibration.pairs:
        report = pair.selected
        out.append({"camera": pair.camera, "light": pair.light, "form": pair.model.form.name,
                    "train_mean_de2000": round(report.train_mean_de2000, 3), "train_max_de2000": round(report.train_max_de2000, 3),
                    "loo_mean_de2000": round(report.loo_mean_de2000, 3), "loo_max_de2000": round(report.loo_max_de2000, 3)})
    return out


def calibrate_colour(args: argparse.Namespace) -> int:
    """`cell calibrate colour`: measure the ColorChecker, fit the 12 models, save them."""
    from cell.calibrate.colour import calibrate_colour_job

    from cell.cli.main import default_site

    head = head_calibration(args.calibration)
    site = load_site(args.site or default_site())
    devices, truth = open_cell(site, sim=args.sim, scale=args.scale or 1.0, seed=args.seed)
    devices.connect()
    try:
        place = truth.place_colour_chart if truth is not None else None
        calibration = calibrate_colour_job(devices, site, head, section=args.section, place_chart=place,
                                           hand_eye=hand_eye_beside(args.calibration))
    finally:
        devices.close()
    out = args.out or args.calibration.with_name("colour-calibration.json")
    calibration.save(out)
    print(json.dumps({"calibration": str(out), "id": calibration.id, "head_calibration_id": head.id,
                      "pairs": pair_summary(calibration)}, indent=1))
    return 0


def colour_check(args: argparse.Namespace) -> int:
    """`cell colour-check --sim`: held-out colours, the floor, highlights and consistency."""
    from cell.backends import HardwareUnavailableError
    from cell.cli.main import default_site
    from cell.calibrate.colour import calibrate_colour_job
    from cell.checks.colour import run_colour_check
    from scancolour.calibration_file import ColourCalibration

    if not args.sim:
        raise HardwareUnavailableError("the colour check puts virtual charts up; run it with --sim")
    head = head_calibration(args.calibration)
    site = load_site(args.site or default_site())
    devices, truth = open_cell(site, sim=True, scale=args.scale or 1.0, seed=args.seed)
    colour_file = args.colour_calibration or args.calibration.with_name("colour-calibration.json")
    hand_eye = hand_eye_beside(args.calibration)
    devices.connect()
    try:
        if colour_file.is_file():
            calibration = ColourCalibration.load(colour_file)
        else:
            print(f"{colour_file} does not exist: calibrating colour first", file=sys.stderr)
            calibration = calibrate_colour_job(devices, site, head, section=args.section, place_chart=truth.place_colour_chart,
                                               hand_eye=hand_eye)
            truth.remove_artefact(calibration.chart)
            calibration.save(colour_file)
        result = run_colour_check(devices, truth, site, head, calibration, section=args.section, hand_eye=hand_eye)
    finally:
        devices.close()
    print(json.dumps({"scale": args.scale or 1.0, **result}, indent=None if args.json else 1))
    return 0
