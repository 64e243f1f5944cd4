"""`cell run SITE --section NAME [--sim] [--yes] [--resume]`: scan a section into the archive."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from cell.run.plan import RunError

PAUSED_EXIT = 3


def add_run_parser(commands) -> None:  # type: ignore[no-untyped-def]
    run = commands.add_parser("run", help="scan one section: every station's automatic poses, then the manual ones")
    run.add_argument("site", type=Path, nargs="?", default=None, help="site file (default: sites/demo-cabinet.toml)")
    run.add_argument("--section", required=True, help="the section to scan")
    run.add_argument("--sim", action="store_true", help="use the virtual cell")
    run.add_argument("--scale", type=float, default=None, help="virtual cameras at this fraction of full resolution (default 1)")
    run.add_argument("--seed", type=int, default=None, help="virtual cell seed (default 2026)")
    run.add_argument("--yes", action="store_true", help="do not wait for the operator to confirm each platform position "
                                                        "(unattended scripts on the virtual cell)")
    run.add_argument("--resume", action="store_true", help="continue the section's newest unfinished run")
    run.add_argument("--new", action="store_true", help="start a new run although an unfinished one exists")
    run.add_argument("--archive", type=Path, default=Path("archive"), help="the archive's root folder (default archive)")
    run.add_argument("--calibration", type=Path, default=Path("head-calibration.json"), help="head calibration (default head-calibration.json)")
    run.add_argument("--colour-calibration", type=Path, default=None, help="colour calibration (default colour-calibration.json beside "
                                                                            "the head calibration)")
    run.add_argument("--hand-eye", type=Path, default=None, help="hand-eye calibration (default hand-eye-calibration.json beside the "
                                                                   "head calibration, else the nominal design)")
    run.add_argument("--station", action="append", default=None, metavar="POSITION:LIFT_MM",
                     help="only this station, e.g. P1:700 (repeatable; default every station of the section)")
    run.add_argument("--poses", type=int, default=25, metavar="N", help="automatic poses per station (default 25)")
    run.add_argument("--fill-holes", type=int, default=4, metavar="N",
                     help="after each station's automatic poses, up to N manual poses aimed at the holes coverage left (default 4; 0: "
                          "none; a resumed run keeps what it was started with)")
    run.add_argument("--manual", type=Path, default=None, help="JSON list of clicked manual poses to queue: platform_position, "
                                                               "lift_height_mm, point_mm and normal (room frame), optional tilt_deg")
    run.add_argument("--dry-run", action="store_true", help="plan and print the run; nothing moves")
    run.add_argument("--json", action="store_true", help="print the run's report as one JSON object on one line")


def _stations(values: list[str] | None) -> list[tuple[str, float]] | None:
    if not values:
        return None
    out = []
    for value in values:
        name, _, height = value.rpartition(":")
        try:
            out.append((name, float(height)))
        except ValueError:
            raise RunError(f"--station {value!r}: write it as POSITION:LIFT_MM, e.g. P1:700") from None
    return out


def confirm_hook(yes: bool):  # type: ignore[no-untyped-def]
    """The platform confirmation: with ``yes`` said and logged, else asked at the terminal."""
    def confirm(name: str, where: str) -> bool:
        if yes:
            print(f"platform position {name} ({where}): confirmed by --yes", file=sys.stderr)
            return True
        answer = input(f"Move the platform to {name} ({where}), level it, then press Enter (q to stop): ")
        return answer.strip().lower() not in ("q", "quit", "n", "no", "stop")
    return confirm


def run(args: argparse.Namespace) -> int:
    """Plan (or resume) and run the section; print its report."""
    from cell.run.engine import RunHooks, RunPaused
    from cell.run.session import RunSession

    if not args.yes and not args.dry_run and not sys.stdin.isatty():
        raise RunError("`cell run` waits at each platform position for the operator to confirm it, but no one can answer here: "
                         "run it at a terminal, or add --yes for an unattended run on the virtual cell")
    session = RunSession.open(args, _stations(args.station))
    if args.dry_run:
        print("\n".join(session.dry_run()))
        return 0
    try:
        report = session.execute(RunHooks(confirm_platform=confirm_hook(args.yes)), sim=args.sim, scale=args.scale or 1.0, seed=args.seed,
                                 head=args.calibration, colour=args.colour_calibration)
    except RunPaused as paused:
        print(f"paused: {paused}", file=sys.stderr)
        return PAUSED_EXIT
    print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
    return 0


def summary_lines(report: dict) -> list[str]:
    lines = [f"run {report['run_id']}: {report['measurements']} measurements, {report['failed']} failed, "
             f"{report['ik_failures']} IK failures, {report['clearance_violations']} clearance violations"]
    for s in report["stations"]:
        lines.append(f"  {s['platform_position']} at lift {s['lift_height_mm']:.0f} mm: {s['automatic']} automatic + {s['manual']} manual, "
                     f"coverage {100 * s['coverage_auto']:.1f} % after the automatic poses, {100 * s['coverage']:.1f} % after all"
                     + (f"; {s['holes_left']} holes left, the largest {s['largest_hole_mm2']:.0f} mm2" if s["holes_left"] else ""))
    lines += [f"  pose {index} failed: {reason}" for index, reason in report["failures"].items()]
    lines.append(f"report {report['report']}")
    return lines
