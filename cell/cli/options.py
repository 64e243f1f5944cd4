"""Options several commands share, turned into typed values for the jobs."""

from __future__ import annotations

import argparse
from pathlib import Path

from cell.calibrate.files import HEAD_NAME
from cell.site.model import Site
from cell.site.parse import default_site_path, load_site

DEFAULT_SECTION = "north-panel-A"


def command_parser(
    subparsers: argparse._SubParsersAction, name: str, *, help: str, description: str
) -> argparse.ArgumentParser:
    """A command's parser: ``help`` its line in `cell --help`, ``description`` (what it does,
    writes and exits with) its `cell NAME --help`, laid out as written."""
    parser: argparse.ArgumentParser = subparsers.add_parser(
        name,
        help=help,
        description=description,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    return parser


def add_site_argument(parser: argparse.ArgumentParser) -> None:
    """The site file as an optional positional argument."""
    parser.add_argument(
        "site",
        type=Path,
        nargs="?",
        default=None,
        help="site file (default: sites/demo-cabinet.toml)",
    )


def add_cell_options(
    parser: argparse.ArgumentParser,
    *,
    sim: str | None = "use the virtual cell",
    scale_default: float = 1.0,
    hardware: bool = True,
) -> None:
    """--site, --scale and --seed (the virtual cell's), --sim with the help ``sim``, and
    (unless ``hardware`` is False: virtual-only commands) --hardware."""
    parser.add_argument(
        "--site", type=Path, default=None, help="site file (default: sites/demo-cabinet.toml)"
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=None,
        help=f"virtual cameras at this fraction of full resolution (default {scale_default:g})",
    )
    parser.add_argument("--seed", type=int, default=None, help="virtual cell seed (default 2026)")
    if sim is not None:
        parser.add_argument("--sim", action="store_true", help=sim)
    if sim is not None and hardware:
        parser.add_argument(
            "--hardware",
            type=Path,
            default=None,
            help="the real cell's hardware file (docs/hardware-file.md)",
        )


def add_section_option(parser: argparse.ArgumentParser, help: str) -> None:
    parser.add_argument(
        "--section", default=DEFAULT_SECTION, help=f"{help} (default {DEFAULT_SECTION})"
    )


def add_head_calibration_option(parser: argparse.ArgumentParser, help: str) -> None:
    parser.add_argument(
        "--calibration", type=Path, default=Path(HEAD_NAME), help=f"{help} (default {HEAD_NAME})"
    )


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on one line")


def site_of(args: argparse.Namespace) -> Site:
    """The site file of ``--site`` (or positional ``site``), else the demo site."""
    return load_site(args.site or default_site_path())


def scale_of(args: argparse.Namespace) -> float:
    return float(args.scale or 1.0)
