"""`cell run SITE --section NAME [--sim] [--yes] [--resume]`: scan a section into the archive."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from cell.calibrate.files import COLOUR_NAME, HEAD_NAME
from cell.cli.options import add_site_argument, command_parser, site_of
from cell.run.plan import RunError

if TYPE_CHECKING:
    from cell.run.session import RunSession

PAUSED_EXIT = 3

DESCRIPTION = f"""Scans one section: at each station (platform position and lift height) its
automatic poses, then manual ones (aimed at the holes coverage left, and any clicked ones);
between platform positions it waits for the operator. Every pose is checked for reach, joint
limits and wall clearance before the arm moves; a pose that fails is recorded and skipped;
a protective stop or a silent device pauses the run with lights and projector off and the arm
stopped (--resume goes on without losing or repeating a measurement).

Writes into --archive: each measurement as ARCHIVE/YYYYMMDD/position/height/auto|manual/
YYYYMMDD_HHMMSS/ (points and record), and the run's folder (plan, journal, report.json).
Needs {HEAD_NAME} and {COLOUR_NAME} (beside it); --dry-run prints the plan and moves nothing.

Exit codes: 0 done; 2 a problem to mend (the message says what); 3 paused safely (resume
with --resume); 130 interrupted (devices safe)."""


def add_parser(commands: argparse._SubParsersAction) -> None:
    parser = command_parser(
        commands,
        "run",
        help="scan one section: every station's automatic poses, then the manual ones",
        description=DESCRIPTION,
    )
    add_site_argument(parser)
    parser.add_argument("--section", required=True, help="the section to scan")
    parser.add_argument("--sim", action="store_true", help="use the virtual cell")
    parser.add_argument(
        "--hardware",
        type=Path,
        default=None,
        help="the real cell's hardware file (docs/hardware-file.md)",
    )
    parser.add_argument(
        "--scale",
        type=float,
        default=None,
        help="virtual cameras at this fraction of full resolution (default 1)",
    )
    parser.add_argument("--seed", type=int, default=None, help="virtual cell seed (default 2026)")
    parser.add_argument(
        "--yes",
        action="store_true",
        help="do not wait for the operator to confirm each platform position "
        "(unattended scripts on the virtual cell)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the section's newest unfinished run"
    )
    parser.add_argument(
        "--new", action="store_true", help="start a new run although an unfinished one exists"
    )
    parser.add_argument(
        "--archive",
        type=Path,
        default=Path("archive"),
        help="the archive's root folder (default archive)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        default=Path(HEAD_NAME),
        help=f"head calibration (default {HEAD_NAME})",
    )
    parser.add_argument(
        "--colour-calibration",
        type=Path,
        default=None,
        help=f"colour calibration (default {COLOUR_NAME} beside the head calibration)",
    )
    parser.add_argument(
        "--hand-eye",
        type=Path,
        default=None,
        help="hand-eye calibration (default hand-eye-calibration.json "
        "beside the head calibration, else the nominal design)",
    )
    parser.add_argument(
        "--station",
        action="append",
        default=None,
        metavar="POSITION:LIFT_MM",
        help="only this station, e.g. P1:700 (repeatable; default every station of the section)",
    )
    parser.add_argument(
        "--poses",
        type=int,
        default=25,
        metavar="N",
        help="automatic poses per station (default 25)",
    )
    parser.add_argument(
        "--fill-holes",
        type=int,
        default=4,
        metavar="N",
        help="after each station's automatic poses, up to N manual poses aimed at the holes "
        "coverage "
        "left (default 4; 0: none; a resumed run keeps what it was started with)",
    )
    parser.add_argument(
        "--manual",
        type=Path,
        default=None,
        help="JSON list of clicked manual poses to queue: platform_position, lift_height_mm, "
        "point_mm and "
        "normal (room frame), optional tilt_deg",
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="plan and print the run; nothing moves"
    )
    parser.add_argument(
        "--json", action="store_true", help="print the run's report as one JSON object on one line"
    )
    parser.set_defaults(run=run)


def stations_of(values: list[str] | None) -> list[tuple[str, float]] | None:
    """``--station`` values (``POSITION:LIFT_MM``) as (position, lift height mm) pairs."""
    if not values:
        return None
    out = []
    for value in values:
        name, _, height = value.rpartition(":")
        try:
            out.append((name, float(height)))
        except ValueError:
            raise RunError(
                f"--station {value!r}: write it as POSITION:LIFT_MM, e.g. P1:700"
            ) from None
    return out


def confirm_hook(yes: bool) -> Callable[[str, str], bool]:
    """The platform confirmation: with ``yes`` said and logged, else asked at the terminal."""

    def confirm(name: str, where: str) -> bool:
        if yes:
            print(f"platform position {name} ({where}): confirmed by --yes", file=sys.stderr)
            return True
        answer = input(
            f"Move the platform to {name} ({where}), level it, then press Enter (q to stop): "
        )
        return answer.strip().lower() not in ("q", "quit", "n", "no", "stop")

    return confirm


def run(args: argparse.Namespace) -> int:
    """Plan (or resume) and run the section; print its report."""
    from cell.run.engine import RunHooks, RunPaused

    if not args.yes and not args.dry_run and not sys.stdin.isatty():
        raise RunError(
            "`cell run` waits at each platform position for the operator to confirm it, but no one "
            "can "
            "answer here: run it at a terminal, or add --yes for an unattended run on the virtual "
            "cell"
        )
    session = _session(args)
    if args.dry_run:
        print("\n".join(session.dry_run()))
        return 0
    try:
        report = session.execute(
            RunHooks(confirm_platform=confirm_hook(args.yes)),
            sim=args.sim,
            scale=args.scale or 1.0,
            seed=args.seed,
            head=args.calibration,
            colour=args.colour_calibration,
            hardware=args.hardware,
        )
    except RunPaused as paused:
        print(f"paused: {paused}", file=sys.stderr)
        return PAUSED_EXIT
    print(json.dumps(report) if args.json else "\n".join(summary_lines(report)))
    return 0


def _session(args: argparse.Namespace) -> RunSession:
    """The run the arguments ask for: resumed, or newly planned (with any clicked poses)."""
    from cell.calibrate.files import hand_eye_calibration
    from cell.calibrate.hand_eye.file import DEFAULT_NAME as HAND_EYE_NAME
    from cell.run.session import RunSession
    from planning.view_plan import PlanSettings

    site = site_of(args)
    hand_eye = hand_eye_calibration(
        args.hand_eye, default=Path(args.calibration).parent / HAND_EYE_NAME
    )
    return RunSession.start(
        site,
        args.section,
        args.archive,
        hand_eye,
        resume=args.resume,
        new=args.new or args.dry_run,
        stations=stations_of(args.station),
        manual=args.manual,
        settings=PlanSettings(max_poses=args.poses),
        fill_holes=args.fill_holes,
    )


def summary_lines(report: dict) -> list[str]:
    """What the operator reads at the end of the run."""
    lines = [
        f"run {report['run_id']}: {report['measurements']} measurements, {report['failed']} "
        f"failed, "
        f"{report['ik_failures']} IK failures, {report['clearance_violations']} clearance "
        f"violations"
    ]
    for s in report["stations"]:
        holes = (
            f"; {s['holes_left']} holes left, the largest {s['largest_hole_mm2']:.0f} mm2"
            if s["holes_left"]
            else ""
        )
        lines.append(
            f"  {s['platform_position']} at lift {s['lift_height_mm']:.0f} mm: {s['automatic']} "
            f"automatic + "
            f"{s['manual']} manual, coverage {100 * s['coverage_auto']:.1f} % after the automatic "
            f"poses, "
            f"{100 * s['coverage']:.1f} % after all{holes}"
        )
    lines += [f"  pose {index} failed: {reason}" for index, reason in report["failures"].items()]
    lines.append(f"report {report['report']}")
    return lines
