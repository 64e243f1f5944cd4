"""`cell archive ls` and `cell archive show`: find a measurement in the archive."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.archive import measurements, read_record, verify_measurement


def _line(root: Path, folder: Path, record: dict) -> str:
    where = folder.relative_to(root)
    extra = f"{record['points']} points" if record["status"] == "ok" else f"failed: {record.get('reason', 'no reason recorded')}"
    return f"{where}  {record.get('section', '?')}  {record['status']}  {extra}"


def archive(args: argparse.Namespace) -> int:
    """ls: every measurement (of --day), a line each; show: one measurement's record (checked
    against its checksums with --verify)."""
    if args.action == "ls":
        root = Path(args.path)
        if not root.is_dir():
            raise FileNotFoundError(f"{root}: no archive there (the folder `cell run` writes to)")
        found = measurements(root, args.day)
        for folder in found:
            print(_line(root, folder, read_record(folder)))
        print(f"{len(found)} measurements")
        return 0
    record = verify_measurement(Path(args.path)) if args.verify else read_record(Path(args.path))
    print(json.dumps(record, indent=1))
    if args.verify:
        print(f"checksums verified: {', '.join(record['files']) or 'no files'}")
    return 0
