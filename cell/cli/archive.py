"""`cell archive ls` and `cell archive show`: find a measurement in the archive."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.archive.store import measurements, read_record, verify_measurement


def _line(root: Path, folder: Path, record: dict) -> str:
    where = folder.relative_to(root)
    run = record.get("run", {})
    extra = f"{record['points']} points" if record["status"] == "ok" else f"failed: {record.get('failure', 'no reason recorded')}"
    return f"{where}  {run.get('section', '?')}  {run.get('label', '')}  {record['status']}  {extra}"


def archive(args: argparse.Namespace) -> int:
    """ls: every measurement (of --day), a line each; show: one measurement's record (checked
    against its checksums with --verify); export: a node's measurements to --out (E57 or PLY
    by --format, else by its suffix)."""
    if args.action == "export":
        return _export(args)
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


def _export(args: argparse.Namespace) -> int:
    from cell.archive.export import export_e57, export_ply, node_measurements

    if args.out is None:
        raise FileNotFoundError("export needs --out FILE (.e57 or .ply)")
    kind = args.format or Path(args.out).suffix.lstrip(".").lower()
    if kind not in ("e57", "ply"):
        raise FileNotFoundError(f"{args.out}: say --format e57 or --format ply (or give the file that suffix)")
    count = len(node_measurements(Path(args.path)))
    out = (export_e57 if kind == "e57" else export_ply)(Path(args.path), Path(args.out))
    print(f"{out}: {count} measurements ({kind.upper()}, {out.stat().st_size / 1e6:.0f} MB)")
    return 0
