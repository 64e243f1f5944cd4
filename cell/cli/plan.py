"""`cell plan SITE --dry-run`: the whole site planned and quoted, nothing moved."""

from __future__ import annotations

import argparse
import json
import sys


def summary_lines(campaign: dict) -> list[str]:
    """What a team reads to quote the room."""
    lines = [f"{campaign['site']}: {_count(len(campaign['sections']), 'section')}, {_count(campaign['stations'], 'station')}, "
             f"{_count(campaign['measurements'], 'automatic measurement')}"]
    for section in campaign["sections"]:
        width, height = section["size_mm"]
        gap = 1.0 - section["planned_coverage"]
        lines.append(f"{section['section']} ({section['wall']}, {width:.0f} x {height:.0f} mm): planned coverage "
                     f"{100 * section['planned_coverage']:.1f} %" + (f"; {100 * gap:.1f} % is in no station's window: add a lift "
                                                                     "height or a platform position" if gap > 0.005 else ""))
        for station in section["stations"]:
            if "unreachable" in station:
                lines.append(f"  {station['platform_position']} at lift {station['lift_height_mm']:.0f} mm: {station['unreachable']}")
                continue
            u0, u1, v0, v1 = station["window_mm"]
            refused = f", {len(station['refused'])} refused" if station["refused"] else ""
            lines.append(f"  {station['platform_position']} at lift {station['lift_height_mm']:.0f} mm: {station['poses']} poses"
                         f"{refused}, window {u0:.0f}-{u1:.0f} x {v0:.0f}-{v1:.0f} mm, neighbours overlap >= "
                         f"{100 * station['neighbour_overlap']:.0f} %, {station['duration_s'] / 60:.1f} min")
    lines.append(f"total: {campaign['scanning_hours']:.1f} h of scanning, {campaign['days']:.2f} days at "
                 f"{campaign['hours_per_day']:g} h a day, {campaign['data_gb']:.1f} GB of points")
    return lines


def _count(n: int, thing: str) -> str:
    return f"{n} {thing}{'' if n == 1 else 's'}"


def plan(args: argparse.Namespace) -> int:
    """Plan every section of the site; with --json one JSON object on one line."""
    from cell.backends import HardwareUnavailableError
    from cell.run.campaign import plan_campaign
    from cell.cli.main import default_site, hand_eye_calibration
    from cell.progress import ProgressLine
    from cell.site.parse import load_site
    from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics

    if not args.dry_run:
        raise HardwareUnavailableError("`cell plan` plans for a quote only in this version: run it with --dry-run "
                                       "(`cell run` will plan each section as it goes)")
    site = load_site(args.site or default_site())
    campaign = plan_campaign(site, ArmKinematics(UR10E_DH, UR10E_LIMITS), hand_eye_calibration(args.hand_eye),
                             progress=ProgressLine("plan"))
    print(json.dumps(campaign) if args.json else "\n".join(summary_lines(campaign)), file=sys.stdout)
    return 0
