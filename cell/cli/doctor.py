"""`cell doctor [--hardware FILE]`: check this installation, and the cell's devices."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.cli.options import command_parser

DESCRIPTION = """What this installation is made of and whether it works: the Python and package
versions, libusb (which open3d needs), that `import colour` is colour-science, that open3d
imports and that OpenCV's hand-eye calibration is a correct version.

With --hardware FILE, also every device the hardware file names (docs/hardware-file.md): the
arm's controller (RTDE handshake, dashboard, script port), the lift and the light controller
(their port answers as the right model and serial number). Nothing moves; the lights stay
off. Writes nothing.

Exit codes: 0 everything works; 1 something does not (the line says what to fix); 2 a
malformed hardware file."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands, "doctor", help="check this installation", description=DESCRIPTION
    )
    parser.add_argument(
        "--hardware", type=Path, default=None, help="also check the devices of this hardware file"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from cell.doctor import diagnose

    report = diagnose()
    if args.hardware is not None:
        report |= _hardware(args.hardware)
        report["ok"] = report["ok"] and report["hardware_ok"]
    print(json.dumps(report) if args.json else "\n".join(f"{k:24} {v}" for k, v in report.items()))
    return 0 if report["ok"] else 1


def _hardware(path: Path) -> dict:
    from cell.hardware.doctor import check_hardware
    from cell.hardware.file import load_hardware

    hardware = load_hardware(path)
    checks = check_hardware(hardware)
    found: dict = {
        f"device {c.device}": ("ok: " if c.ok else "FAILED: ") + c.detail for c in checks
    }
    found["hardware_ok"] = all(c.ok for c in checks)
    return found
