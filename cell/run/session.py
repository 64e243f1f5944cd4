"""One `cell run` session: the site, the run's plan and folder, the calibrations, the devices.

Used by the command line and by `cell demo` (which brings its own connected devices)."""

from __future__ import annotations

import json
import logging
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.devices.bundle import CellDevices
from cell.measure.capture import settings_for
from cell.pose.stations import nominal_T_room_base
from cell.progress import ProgressLine
from cell.run.coverage import hole_poses
from cell.run.engine import RunEngine, RunHooks, RunPaused
from cell.run.job import (
    log_event,
    refuse_if_unfinished,
    resumable,
    run_folder,
    run_report,
    save_report,
)
from cell.run.measurement import Processing
from cell.run.plan import PlannedPose, RunError, RunPlan, dry_run_lines
from cell.run.planner import clicked_pose, plan_run, station_of
from cell.site.model import Site
from headdriver.calibration.file import HeadCalibration
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics
from planning.safety import PoseRejected
from planning.view_plan import PlanSettings
from scancolour.calibration_file import ColourCalibration

logger = logging.getLogger("scancell.cell")
KINEMATICS = ArmKinematics(UR10E_DH, UR10E_LIMITS)


@dataclass
class RunSession:
    """A run ready to execute: ``resumed`` whether its plan came from an unfinished run."""

    site: Site
    plan: RunPlan
    folder: Path
    archive: Path
    hand_eye: HandEyeCalibration | None
    resumed: bool

    @classmethod
    def start(
        cls,
        site: Site,
        section: str,
        archive: Path,
        hand_eye: HandEyeCalibration | None,
        *,
        resume: bool = False,
        new: bool = False,
        stations: list[tuple[str, float]] | None = None,
        manual: Path | None = None,
        settings: PlanSettings = PlanSettings(),
        fill_holes: int = 0,
    ) -> RunSession:
        """The section's newest unfinished run (``resume``: as it was planned, ``fill_holes``
        included), or a new plan (refused while one is unfinished, unless ``new``) with up to
        ``fill_holes`` manual poses a station for the holes its automatic poses leave."""
        if resume:
            plan, folder = resumable(archive, section)
            if plan.hand_eye_id != (hand_eye.id if hand_eye else None):
                logger.warning(
                    "run %s was planned with hand-eye calibration %s, resuming with %s",
                    plan.run_id,
                    plan.hand_eye_id,
                    hand_eye.id if hand_eye else None,
                )
            return cls(site, plan, folder, Path(archive), hand_eye, True)
        if not new:
            refuse_if_unfinished(archive, section)
        plan = replace(
            plan_run(site, section, KINEMATICS, hand_eye, stations=stations, settings=settings),
            fill_holes=fill_holes,
        )
        if manual is not None:
            plan = plan.with_manual(clicked_poses(site, plan, manual, hand_eye))
        return cls(site, plan, run_folder(archive, plan.run_id), Path(archive), hand_eye, False)

    def dry_run(self) -> list[str]:
        return dry_run_lines(self.plan)

    def execute(
        self,
        hooks: RunHooks,
        *,
        sim: bool,
        scale: float,
        seed: int | None,
        head: Path,
        colour: Path | None,
        hardware: Path | None = None,
    ) -> dict:
        """Open the cell (the virtual one, or that of the ``hardware`` file), run, close it;
        the report."""
        from cell.backends import open_cell

        processing = load_processing(
            self.site, head, colour, self.hand_eye, source="virtual" if sim else "hardware"
        )
        with open_cell(
            self.site, sim=sim, scale=scale, seed=seed, hardware=hardware
        ).devices as devices:
            return self.execute_on(devices, processing, hooks)

    def execute_on(
        self, devices: CellDevices, processing: Processing, hooks: RunHooks, *, at_least: int = 0
    ) -> dict:
        """Run on ``devices`` (connected); journal it; return and save the report. A head
        calibration of other cameras is refused before anything moves. Holes are filled as
        the plan says (``at_least``: that many manual poses a station even for small holes)."""
        processing.head.check_cameras(tuple(str(camera.info.serial) for camera in devices.cameras))
        if not self.resumed:
            self.plan.save(self.folder)
        log_event(self.folder, "resumed" if self.resumed else "started", poses=len(self.plan.poses))
        hooks.progress = hooks.progress or ProgressLine("run")
        if self.plan.fill_holes > 0:
            hooks.queue_manual = lambda station, plan: self._holes(
                station, plan, self.plan.fill_holes, at_least
            )
        engine = RunEngine(
            devices, self.site, self.plan, self.archive, processing, hooks, self.folder
        )
        try:
            engine.run()
        except RunPaused as paused:
            log_event(self.folder, "paused", reason=str(paused))
            raise
        except BaseException as exc:
            log_event(self.folder, "stopped", reason=f"{type(exc).__name__}: {exc}")
            raise
        self.plan = engine.plan
        report = {
            **run_report(self.archive, self.site, self.plan),
            "report": str(self.folder / "report.json"),
        }
        save_report(self.folder, report)
        log_event(
            self.folder, "finished", measurements=report["measurements"], failed=report["failed"]
        )
        return report

    def _holes(
        self, station: tuple[str, float], plan: RunPlan, limit: int, at_least: int
    ) -> list[PlannedPose]:
        poses, coverage = hole_poses(
            self.archive,
            self.site,
            plan,
            station,
            KINEMATICS,
            self.hand_eye,
            limit=limit,
            at_least=at_least,
        )
        print(
            f"{station[0]} at lift {station[1]:.0f} mm: "
            f"{100 * coverage.fraction:.1f} % covered by the automatic poses, "
            f"{len(coverage.holes)} holes; {len(poses)} manual poses queued for the largest",
            file=sys.stderr,
        )
        return poses


def load_processing(
    site: Site, head: Path, colour: Path | None, hand_eye: HandEyeCalibration | None, *, source: str
) -> Processing:
    """The calibrations a run measures through (errors naming the missing file and the command
    that makes it)."""
    head = Path(head)
    if not head.is_file():
        raise FileNotFoundError(
            f"{head}: no head calibration; make one with `cell calibrate head` "
            "(--sim on the virtual cell)"
        )
    colour = head.parent / "colour-calibration.json" if colour is None else Path(colour)
    if not colour.is_file():
        raise FileNotFoundError(
            f"{colour}: no colour calibration; make one with "
            f"`cell calibrate colour --calibration {head}`"
        )
    return Processing(
        HeadCalibration.load(head),
        ColourCalibration.load(colour),
        hand_eye,
        settings_for(site),
        source=source,
    )


def clicked_poses(
    site: Site, plan: RunPlan, path: Path, hand_eye: HandEyeCalibration | None
) -> list[PlannedPose]:
    """The manual poses of a clicks file that pass their check (refused ones are said on
    stderr)."""
    try:
        clicks = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise RunError(f"{path}: not a JSON list of clicked poses ({exc})") from None
    if not isinstance(clicks, list):
        raise RunError(f"{path}: not a JSON list of clicked poses ()") from None
    poses = []
    for k, click in enumerate(clicks):
        try:
            station = (str(click["platform_position"]), float(click["lift_height_mm"]))
            T_room_base = nominal_T_room_base(station_of(site, plan.section, station))
            poses.append(
                clicked_pose(
                    plan,
                    site,
                    station,
                    np.asarray(click["point_mm"], dtype=float),
                    np.asarray(click["normal"], dtype=float),
                    KINEMATICS,
                    hand_eye,
                    T_room_base,
                    tilt_deg=tuple(click.get("tilt_deg", (0.0, 0.0))),
                    label=f"{station[0]} lift {station[1]:.0f} clicked {k + 1}",
                )
            )
        except PoseRejected as refusal:
            print(f"{path}: click {k + 1} not queued: {refusal}", file=sys.stderr)
        except (KeyError, TypeError, ValueError) as exc:
            raise RunError(
                f"{path}: click {k + 1}: {exc} "
                "(each needs platform_position, lift_height_mm, point_mm, normal)"
            ) from None
    return poses
