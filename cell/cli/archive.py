"""`cell archive ls|show|export`: find measurements in the dated archive, and export them."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.cli.options import command_parser

DESCRIPTION = """The dated archive (YYYYMMDD/position/height/auto|manual/measurement), read only.
  ls ARCHIVE [--day D]        every measurement (of one day), a line each
  show FOLDER [--verify]      one measurement's record, checked against its checksums
  export NODE --out FILE      a node's measurements (any folder of the tree) to one E57 or
                              PLY file, which is never overwritten

Exit codes: 0 done; 2 a problem to mend (no archive there, a checksum that does not match)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands, "archive", help="find measurements in the dated archive", description=DESCRIPTION
    )
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    listing = actions.add_parser("ls", help="every measurement, a line each")
    listing.add_argument("path", type=Path, help="the archive's root folder")
    listing.add_argument("--day", default=None, help="only this day (YYYYMMDD)")
    listing.set_defaults(run=_ls)
    show = actions.add_parser("show", help="one measurement's record")
    show.add_argument("path", type=Path, help="a measurement folder")
    show.add_argument(
        "--verify", action="store_true", help="check the files against their checksums"
    )
    show.set_defaults(run=_show)
    export = actions.add_parser("export", help="a node's measurements to one E57 or PLY file")
    export.add_argument(
        "path", type=Path, help="any folder of the archive's tree (a day, position, height, kind)"
    )
    export.add_argument(
        "--out",
        type=Path,
        required=True,
        help="the file to write (.e57 or .ply; never overwritten)",
    )
    export.add_argument(
        "--format",
        choices=["e57", "ply"],
        default=None,
        help="the format (default: from --out's suffix)",
    )
    export.set_defaults(run=_export)


def _ls(args: argparse.Namespace) -> int:
    from cell.archive.store import measurements, read_record

    root = Path(args.path)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no archive there (the folder `cell run` writes to)")
    found = measurements(root, args.day)
    for folder in found:
        print(_line(root, folder, read_record(folder)))
    print(f"{len(found)} measurements")
    return 0


def _line(root: Path, folder: Path, record: dict) -> str:
    where = folder.relative_to(root)
    run = record.get("run", {})
    if record["status"] == "ok":
        extra = f"{record['points']} points"
    else:
        extra = f"failed: {record.get('failure', 'no reason recorded')}"
    return (
        f"{where}  {run.get('section', '?')}  {run.get('label', '')}  {record['status']}  {extra}"
    )


def _show(args: argparse.Namespace) -> int:
    from cell.archive.store import read_record, verify_measurement

    record = verify_measurement(Path(args.path)) if args.verify else read_record(Path(args.path))
    print(json.dumps(record, indent=1))
    if args.verify:
        print(f"checksums verified: {', '.join(record['files']) or 'no files'}")
    return 0


def _export(args: argparse.Namespace) -> int:
    from cell.archive.export import export_e57, export_ply, node_measurements

    kind = args.format or Path(args.out).suffix.lstrip(".").lower()
    if kind not in ("e57", "ply"):
        raise FileNotFoundError(
            f"{args.out}: say --format e57 or --format ply (or give the file that suffix)"
        )
    count = len(node_measurements(Path(args.path)))
    out = (export_e57 if kind == "e57" else export_ply)(Path(args.path), Path(args.out))
    print(f"{out}: {count} measurements ({kind.upper()}, {out.stat().st_size / 1e6:.0f} MB)")
    return 0
