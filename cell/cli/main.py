"""The `cell` command line: run the scanning cell, or its virtual twin (--sim)."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from cell.archive.store import ArchiveError
from cell.backends import HardwareUnavailableError
from cell.cli.align import add_align_parser
from cell.cli.run import add_run_parser
from cell.calibrate.colour_chart import ColourChartError
from cell.calibrate.hand_eye.motion import HandEyeError
from cell.measure.point_colour import ColourCaptureError
from cell.run.plan import RunError
from cell.site.schema import SiteFileError
from headdriver.calibration import CalibrationFileError
from headdriver.capture_io import CaptureFormatError
from headdriver.sequence_layout import SequenceError
from headdriver.device import DeviceError
from headdriver.head_calibration import CalibrationError
from planning.safety import PoseRejected
from scancolour.calibration_file import ColourCalibrationError

REPO_SITES = Path(__file__).resolve().parents[1] / "sites"
DEFAULT_SITE = "demo-cabinet.toml"
KNOWN_ERRORS = (SiteFileError, CaptureFormatError, CalibrationFileError, CalibrationError, SequenceError, DeviceError, PoseRejected,
                HardwareUnavailableError, FileExistsError, ColourChartError, ColourCalibrationError,
                ColourCaptureError, HandEyeError, ArchiveError, FileNotFoundError, RunError, ConnectionError)


def default_site() -> Path:
    """sites/demo-cabinet.toml of the working directory, else of the source tree."""
    local = Path("sites") / DEFAULT_SITE
    return local if local.is_file() else REPO_SITES / DEFAULT_SITE


def _add_cell_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--site", type=Path, default=None, help="site file (default: sites/demo-cabinet.toml)")
    parser.add_argument("--scale", type=float, default=None, help="virtual cameras at this fraction of full resolution")
    parser.add_argument("--seed", type=int, default=None, help="virtual cell seed (default 2026)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cell", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log every step")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser("demo", help="the main job on the virtual cell, ending in report.json")
    _add_cell_options(demo)
    demo.add_argument("--out", type=Path, default=Path("demo-output"), help="output folder (default demo-output)")
    capture = commands.add_parser("capture", help="take one raw capture and write it to a folder")
    _add_cell_options(capture)
    capture.add_argument("--sim", action="store_true", help="use the virtual cell")
    capture.add_argument("--out", type=Path, required=True, help="new folder for the capture (must not exist)")
    capture.add_argument("--section", default="north-panel-A", help="section of the site to face")
    capture.add_argument("--at", type=float, nargs=2, metavar=("U_MM", "V_MM"), help="spot in section coordinates (default: centre)")
    capture.add_argument("--hand-eye", type=Path, default=None,
                         help="hand-eye calibration for aiming and the pose record (default hand-eye-calibration.json if "
                              "it exists, else the nominal head design, said in the record)")
    calibrate = commands.add_parser("calibrate", help="calibrate the head (ChArUco board), the head on the arm (hand-eye, "
                                                      "the same board) or colour (ColorChecker)")
    calibrate.add_argument("what", choices=["head", "hand-eye", "colour"], help="what to calibrate")
    _add_cell_options(calibrate)
    calibrate.add_argument("--sim", action="store_true", help="use the virtual cell (it puts the board or chart up itself)")
    calibrate.add_argument("--section", default="north-panel-A", help="section in front of which the board stands")
    calibrate.add_argument("--views", type=int, default=16, help="board views to take (default 16; at least 6 usable)")
    calibrate.add_argument("--poses", type=int, default=20, help="hand-eye: arm poses to take (default 20)")
    calibrate.add_argument("--json", action="store_true", help="hand-eye: print one JSON object on one line")
    calibrate.add_argument("--calibration", type=Path, default=Path("head-calibration.json"),
                           help="hand-eye and colour: the head calibration to measure through (default head-calibration.json)")
    calibrate.add_argument("--out", type=Path, default=None,
                           help="calibration file to write (default head-calibration.json, or hand-eye-calibration.json or "
                                "colour-calibration.json beside the head calibration)")
    verify = commands.add_parser("verify", help="acceptance test after VDI/VDE 2634-2 on the virtual cell")
    _add_cell_options(verify)
    verify.add_argument("--sim", action="store_true", help="use the virtual cell (it places the artefacts itself)")
    verify.add_argument("--json", action="store_true", help="print one JSON object")
    verify.add_argument("--calibration", type=Path, default=Path("head-calibration.json"),
                        help="head calibration to verify (default head-calibration.json; if it does not exist, "
                             "the head is calibrated first and the result saved there)")
    verify.add_argument("--views", type=int, default=16, help="board views when calibrating first")
    verify.add_argument("--section", default="north-panel-A", help="section to measure and stand the artefacts before")
    check = commands.add_parser("colour-check", help="the colour pipeline against colours it was not fitted on (virtual cell)")
    _add_cell_options(check)
    check.add_argument("--sim", action="store_true", help="use the virtual cell (it puts the charts up itself)")
    check.add_argument("--json", action="store_true", help="print one JSON object on one line")
    check.add_argument("--calibration", type=Path, default=Path("head-calibration.json"), help="head calibration (default head-calibration.json)")
    check.add_argument("--colour-calibration", type=Path, default=None,
                       help="colour calibration (default colour-calibration.json beside the head calibration; "
                            "if it does not exist, colour is calibrated first and saved there)")
    check.add_argument("--section", default="north-panel-A", help="section to measure and put the charts up before")
    plan = commands.add_parser("plan", help="plan a whole site (every section) and quote it, nothing moved")
    plan.add_argument("site", type=Path, nargs="?", default=None, help="site file (default: sites/demo-cabinet.toml)")
    plan.add_argument("--dry-run", action="store_true", help="plan and report only (required in this version)")
    plan.add_argument("--json", action="store_true", help="print one JSON object on one line")
    plan.add_argument("--hand-eye", type=Path, default=None,
                      help="hand-eye calibration (default hand-eye-calibration.json if it exists, else the nominal design)")
    add_align_parser(commands)
    archive = commands.add_parser("archive", help="find measurements in the dated archive")
    archive.add_argument("action", choices=["ls", "show", "export"],
                         help="ls ARCHIVE: every measurement; show FOLDER: one record; export NODE: a node's measurements to --out")
    archive.add_argument("path", type=Path, help="the archive (ls), a measurement folder (show) or any folder of the tree (export)")
    archive.add_argument("--out", type=Path, default=None, help="export: the file to write (.e57 or .ply; never overwritten)")
    archive.add_argument("--format", choices=["e57", "ply"], default=None, help="export: the format (default: from --out's suffix)")
    archive.add_argument("--day", default=None, help="ls: only this day (YYYYMMDD)")
    archive.add_argument("--verify", action="store_true", help="show: check the files against their checksums")
    add_run_parser(commands)
    decode = commands.add_parser("decode", help="decode a raw capture folder into a scan (PLY, head frame)")
    decode.add_argument("capture", type=Path, help="capture folder (written by `cell capture` or described the same way)")
    decode.add_argument("--calibration", type=Path, required=True, help="head calibration file (JSON)")
    decode.add_argument("--out", type=Path, required=True, help="scan file to write (.ply); must not exist")
    doctor = commands.add_parser("doctor", help="check this installation")
    doctor.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def _demo(args: argparse.Namespace) -> int:
    from cell.demo.job import run_demo, summary_lines

    report = run_demo(args.site or default_site(), args.out, scale=args.scale or 0.25, seed=args.seed)
    print("\n".join(summary_lines(report)))
    return 0


def _capture(args: argparse.Namespace) -> int:
    from cell.backends import open_cell
    from cell.measure.capture import CaptureRequest, take_capture
    from cell.site.parse import load_site

    site = load_site(args.site or default_site())
    hand_eye = hand_eye_calibration(args.hand_eye)
    devices, _ = open_cell(site, sim=args.sim, scale=args.scale or 1.0, seed=args.seed)
    u, v = args.at if args.at else (None, None)
    devices.connect()
    try:
        _, folder = take_capture(devices, site, CaptureRequest(args.section, u, v, args.out), source="virtual" if args.sim else "hardware",
                                 hand_eye=hand_eye)
    finally:
        devices.close()
    print(folder)
    return 0


def hand_eye_calibration(path: Path | None, default: Path | None = None):  # type: ignore[no-untyped-def]
    """The hand-eye calibration at ``path``; where None, the one at ``default`` (default
    hand-eye-calibration.json here) if it exists, else None (the nominal design; said on stderr)."""
    from cell.calibrate.hand_eye.file import DEFAULT_NAME, HandEyeCalibration

    default = Path(DEFAULT_NAME) if default is None else default
    if path is None and not default.is_file():
        print(f"no {default}: using the nominal head design for the head on the flange (run `cell calibrate hand-eye`)",
              file=sys.stderr)
        return None
    return HandEyeCalibration.load(path or default)


def _calibrate(args: argparse.Namespace) -> int:
    if args.what == "colour":
        from cell.cli.colour import calibrate_colour

        return calibrate_colour(args)
    if args.what == "hand-eye":
        from cell.cli.calibrate_hand_eye import calibrate_hand_eye

        return calibrate_hand_eye(args)
    from cell.backends import open_cell
    from cell.calibrate.head import calibrate_head_job
    from cell.site.parse import load_site

    site = load_site(args.site or default_site())
    devices, truth = open_cell(site, sim=args.sim, scale=args.scale or 1.0, seed=args.seed)
    place = truth.place_charuco if truth is not None else None
    devices.connect()
    try:
        calibration = calibrate_head_job(devices, site, section=args.section, views=args.views, place_board=place)
    finally:
        devices.close()
    out = args.out or Path("head-calibration.json")
    calibration.save(out)
    print(json.dumps({"calibration": str(out), "id": calibration.id, **calibration.report}))
    return 0


def _verify(args: argparse.Namespace) -> int:
    from cell.backends import open_cell
    from cell.calibrate.head import calibrate_head_job
    from cell.site.parse import load_site
    from cell.checks.verify import run_verify
    from headdriver.calibration import HeadCalibration

    if not args.sim:
        raise HardwareUnavailableError("verification places virtual artefacts; run it with --sim")
    site = load_site(args.site or default_site())
    scale = args.scale or 1.0
    devices, truth = open_cell(site, sim=True, scale=scale, seed=args.seed)
    devices.connect()
    try:
        if args.calibration.exists():
            calibration = HeadCalibration.load(args.calibration)
        else:
            print(f"{args.calibration} does not exist: calibrating the head first ({args.views} views)", file=sys.stderr)
            calibration = calibrate_head_job(devices, site, section=args.section, views=args.views, place_board=truth.place_charuco)
            truth.remove_artefact("charuco")
            print(f"calibration {calibration.id} saved to {calibration.save(args.calibration)}", file=sys.stderr)
        result = run_verify(devices, truth, site, calibration, section=args.section, scale=scale)
    finally:
        devices.close()
    if args.json:
        print(json.dumps({k: v for k, v in result.items() if k not in ("positions", "section")}))
    else:
        print(json.dumps(result, indent=1))
    return 0


def _colour_check(args: argparse.Namespace) -> int:
    from cell.cli.colour import colour_check

    return colour_check(args)


def _archive(args: argparse.Namespace) -> int:
    from cell.cli.archive import archive

    return archive(args)


def _plan(args: argparse.Namespace) -> int:
    from cell.cli.plan import plan

    return plan(args)


def _decode(args: argparse.Namespace) -> int:
    from headdriver.calibration import HeadCalibration
    from headdriver.capture_io import read_capture
    from headdriver.decode import decode_capture

    if args.out.exists():
        raise FileExistsError(f"{args.out} already exists; scans are never overwritten. Choose another --out.")
    calibration = HeadCalibration.load(args.calibration)
    scan, maps = decode_capture(read_capture(args.capture), calibration)
    scan.save_ply(args.out)
    decoded = ", ".join(f"cam{i} {100 * m.valid.mean():.1f}%" for i, m in enumerate(maps))
    print(f"{args.out}: {len(scan)} points ({decoded} of pixels), calibration {calibration.id}")
    return 0


def _align(args: argparse.Namespace) -> int:
    from cell.cli.align import align

    return align(args)


def _run(args: argparse.Namespace) -> int:
    from cell.cli.run import run

    return run(args)


def _doctor(args: argparse.Namespace) -> int:
    from cell.doctor import diagnose

    report = diagnose()
    print(json.dumps(report) if args.json else "\n".join(f"{k:24} {v}" for k, v in report.items()))
    return 0 if report["ok"] else 1


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    handler = {"demo": _demo, "capture": _capture, "calibrate": _calibrate, "decode": _decode, "verify": _verify,
               "colour-check": _colour_check, "plan": _plan, "archive": _archive, "run": _run, "align": _align,
               "doctor": _doctor}[args.command]
    try:
        return handler(args)
    except KNOWN_ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: devices were put in their safe state", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
