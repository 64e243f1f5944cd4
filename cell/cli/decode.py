"""`cell decode CAPTURE --calibration FILE --out SCAN.ply`: a raw capture into a scan."""

from __future__ import annotations

import argparse
from pathlib import Path

from cell.cli.options import command_parser

DESCRIPTION = """Decodes a raw capture folder (written by `cell capture`, or another system's
frames described the same way: docs/raw-capture-format.md) with a head calibration into a
scan: phase and Gray code at every exposure, the HDR choice, the phase filter and
triangulation. Writes the points, normals and per-point quality (head frame) as PLY to --out,
which must not exist, and prints how many points and what fraction of pixels decoded.

Exit codes: 0 done; 2 a problem to mend (a malformed capture, a calibration of other
cameras, an existing --out)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "decode",
        help="decode a raw capture folder into a scan (PLY, head frame)",
        description=DESCRIPTION,
    )
    parser.add_argument(
        "capture",
        type=Path,
        help="capture folder (written by `cell capture` or described the same way)",
    )
    parser.add_argument(
        "--calibration", type=Path, required=True, help="head calibration file (JSON)"
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="scan file to write (.ply); must not exist"
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from headdriver.calibration.file import HeadCalibration
    from headdriver.capture_io import read_capture
    from headdriver.decoding.decode import decode_capture

    if args.out.exists():
        raise FileExistsError(
            f"{args.out} already exists; scans are never overwritten. Choose another --out."
        )
    calibration = HeadCalibration.load(args.calibration)
    scan, maps = decode_capture(read_capture(args.capture), calibration)
    scan.save_ply(args.out)
    decoded = ", ".join(f"cam{i} {100 * m.valid.mean():.1f}%" for i, m in enumerate(maps))
    print(f"{args.out}: {len(scan)} points ({decoded} of pixels), calibration {calibration.id}")
    return 0
