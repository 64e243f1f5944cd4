"""`cell doctor`: check this installation."""

from __future__ import annotations

import argparse
import json

from cell.cli.options import command_parser

DESCRIPTION = """What this installation is made of and whether it works: the Python and package
versions, libusb (which open3d needs), that `import colour` is colour-science, that open3d
imports and that OpenCV's hand-eye calibration is a correct version. Writes nothing.

Exit codes: 0 everything works; 1 something does not (the line says what)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands, "doctor", help="check this installation", description=DESCRIPTION
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.doctor import diagnose

    report = diagnose()
    print(json.dumps(report) if args.json else "\n".join(f"{k:24} {v}" for k, v in report.items()))
    return 0 if report["ok"] else 1
