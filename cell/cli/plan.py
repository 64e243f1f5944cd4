"""`cell plan SITE --dry-run`: the whole site planned and quoted, nothing moved."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cell.cli.options import add_json_option, add_site_argument, command_parser, site_of

DESCRIPTION = """Plans every section of a site and quotes it; nothing moves. Each section is
shared among its stations (every platform position at every lift height); each station gets
at most 25 automatic poses spread over its share in reach, every pose checked for reach, joint
limits and wall clearance, in serpentine order. Prints per station the poses, the window, the
least overlap and the minutes; per section the planned coverage and what no station covers;
in total the hours of scanning, the days and the GB of points. Writes nothing.

Exit codes: 0 done; 2 a problem to mend (a malformed site file, no --dry-run)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "plan",
        help="plan a whole site (every section) and quote it, nothing moved",
        description=DESCRIPTION,
    )
    add_site_argument(parser)
    parser.add_argument(
        "--dry-run", action="store_true", help="plan and report only (required in this version)"
    )
    add_json_option(parser)
    parser.add_argument(
        "--hand-eye",
        type=Path,
        default=None,
        help="hand-eye calibration (default hand-eye-calibration.json if it exists, else the "
        "nominal design)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Plan every section of the site; with --json one JSON object on one line."""
    from cell.backends import HardwareUnavailableError
    from cell.calibrate.files import hand_eye_calibration
    from cell.progress import ProgressLine
    from cell.run.campaign import plan_campaign
    from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics

    if not args.dry_run:
        raise HardwareUnavailableError(
            "`cell plan` plans for a quote only in this version: run it with --dry-run "
            "(`cell run` will plan each section as it goes)"
        )
    site = site_of(args)
    campaign = plan_campaign(
        site,
        ArmKinematics(UR10E_DH, UR10E_LIMITS),
        hand_eye_calibration(args.hand_eye),
        progress=ProgressLine("plan"),
    )
    print(json.dumps(campaign) if args.json else "\n".join(summary_lines(campaign)))
    return 0


def summary_lines(campaign: dict) -> list[str]:
    """What a team reads to quote the room."""
    lines = [
        f"{campaign['site']}: {_count(len(campaign['sections']), 'section')}, "
        f"{_count(campaign['stations'], 'station')}, "
        f"{_count(campaign['measurements'], 'automatic measurement')}"
    ]
    for section in campaign["sections"]:
        lines += _section_lines(section)
    lines.append(
        f"total: {campaign['scanning_hours']:.1f} h of scanning, {campaign['days']:.2f} days at "
        f"{campaign['hours_per_day']:g} h a day, {campaign['data_gb']:.1f} GB of points"
    )
    return lines


def _section_lines(section: dict) -> list[str]:
    width, height = section["size_mm"]
    gap = 1.0 - section["planned_coverage"]
    missing = (
        f"; {100 * gap:.1f} % is in no station's window: add a lift height or a platform position"
        if gap > 0.005
        else ""
    )
    lines = [
        f"{section['section']} ({section['wall']}, {width:.0f} x {height:.0f} mm): planned "
        f"coverage "
        f"{100 * section['planned_coverage']:.1f} %{missing}"
    ]
    return lines + [_station_line(station) for station in section["stations"]]


def _station_line(station: dict) -> str:
    where = f"  {station['platform_position']} at lift {station['lift_height_mm']:.0f} mm"
    if "unreachable" in station:
        return f"{where}: {station['unreachable']}"
    u0, u1, v0, v1 = station["window_mm"]
    refused = f", {len(station['refused'])} refused" if station["refused"] else ""
    return (
        f"{where}: {station['poses']} poses{refused}, window {u0:.0f}-{u1:.0f} x {v0:.0f}-{v1:.0f} "
        f"mm, "
        f"neighbours overlap >= {100 * station['neighbour_overlap']:.0f} %, "
        f"{station['duration_s'] / 60:.1f} min"
    )


def _count(n: int, thing: str) -> str:
    return f"{n} {thing}{'' if n == 1 else 's'}"
