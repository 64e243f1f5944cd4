"""The `cell` command line: each command is a module of this package with
``add_parser(subparsers)`` and ``run(args) -> int``; this module puts them together and turns
the errors a user can mend into one line and exit code 2."""

from __future__ import annotations

import argparse
import logging
import sys

from cell.archive.store import ArchiveError
from cell.backends import HardwareUnavailableError
from cell.calibrate.colour_chart import ColourChartError
from cell.calibrate.hand_eye.motion import HandEyeError
from cell.cli import (
    align,
    archive,
    calibrate,
    capture,
    colour_check,
    decode,
    demo,
    doctor,
    plan,
    run,
    verify,
)
from cell.fields import FileFieldError
from cell.measure.point_colour import ColourCaptureError
from cell.run.plan import RunError
from cell.site.schema import UnknownSiteName
from headdriver.calibration.file import CalibrationFileError
from headdriver.calibration.solve import CalibrationError
from headdriver.capture_io import CaptureFormatError
from headdriver.device import DeviceError
from headdriver.sequence_layout import SequenceError
from planning.safety import PoseRejected
from scancolour.calibration_file import ColourCalibrationError

COMMANDS = (
    demo,
    capture,
    calibrate,
    verify,
    colour_check,
    plan,
    align,
    archive,
    run,
    decode,
    doctor,
)
KNOWN_ERRORS = (
    FileFieldError,
    UnknownSiteName,
    CaptureFormatError,
    CalibrationFileError,
    CalibrationError,
    SequenceError,
    DeviceError,
    PoseRejected,
    HardwareUnavailableError,
    FileExistsError,
    ColourChartError,
    ColourCalibrationError,
    ColourCaptureError,
    HandEyeError,
    ArchiveError,
    FileNotFoundError,
    RunError,
    ConnectionError,
)
EXIT_CODES = """exit codes: 0 done; 1 a check failed (doctor); 2 a usage error or a problem to mend
(the message says what); 3 a run paused safely (resume with `cell run --resume`); 130 interrupted"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cell",
        description="Run the scanning cell, or its virtual twin (--sim). `cell COMMAND --help` for "
        "each command.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log every step")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.run(args))
    except KNOWN_ERRORS as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: devices were put in their safe state", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
