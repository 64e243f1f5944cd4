"""Executing a :class:`cell.run.plan.RunPlan`: station by station, pose by pose. The archive is
the run's journal (decision 0014): a measurement is either complete in it or absent, so a run
killed at any moment resumes where it was without losing or repeating one.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cell.archive.store import measurements, read_record
from cell.devices.arm import ProtectiveStopError
from cell.devices.bundle import CellDevices
from cell.devices.platform import PlatformPosition
from cell.pose.positioning import Station
from cell.run.measurement import PoseFailed, Processing, take_pose
from cell.run.plan import PlannedPose, RunPlan
from cell.run.planner import station_of
from cell.site.model import Site
from headdriver.device import DeviceError

logger = logging.getLogger("scancell.cell")


class RunState(enum.Enum):
    READY = "ready"
    WAITING_FOR_PLATFORM = "waiting_for_platform"
    MOVING_LIFT = "moving_lift"
    MEASURING = "measuring"
    PAUSED = "paused"
    STOPPED = "stopped"
    FINISHED = "finished"


class RunPaused(RuntimeError):
    """The run stopped safely before its end (a protective stop, a silent device, the
    operator); ``--resume`` goes on from the first pose not yet in the archive."""


@dataclass
class RunHooks:
    """What the engine calls: ``confirm_platform(name, spot_text)`` True once the operator
    has moved the platform there (False stops the run); ``before_pose`` and ``after_pose``
    (the pose, its archive folder and its record) for each pose; ``progress(done, total,
    text)`` after each pose of this session; ``queue_manual`` below."""

    confirm_platform: Callable[[str, str], bool]
    before_pose: Callable[[PlannedPose], None] | None = None
    after_pose: Callable[[PlannedPose, Path, dict], None] | None = None
    progress: Callable[[int, int, str], None] | None = None
    queue_manual: Callable[[tuple[str, float], RunPlan], list[PlannedPose]] | None = None
    """Called once a station's automatic poses are done (and it has no manual ones yet):
    the manual poses to take there before moving on (e.g. for the holes coverage left)."""


@dataclass
class RunSummary:
    """What a run (this session of it) did: measurements written, poses failed (index ->
    reason), poses already in the archive from earlier sessions."""

    written: list[Path] = field(default_factory=list)
    failed: dict[int, str] = field(default_factory=dict)
    already_done: int = 0


def recorded_poses(root: Path, run_id: str) -> dict[int, Path]:
    """Plan index -> measurement folder of every pose of run ``run_id`` in the archive (ok or
    failed): each measurement's record names its run id and plan index."""
    found = {}
    for folder in measurements(root):
        run = read_record(folder).get("run", {})
        if run.get("id") == run_id:
            found[int(run["plan_index"])] = folder
    return found


class RunEngine:
    """Runs ``plan`` on ``devices`` (connected by the caller) into ``archive``; the plan's
    revisions are saved in ``run_folder``. Constructing it does nothing; :meth:`run` does
    the work."""

    def __init__(
        self,
        devices: CellDevices,
        site: Site,
        plan: RunPlan,
        archive: Path,
        processing: Processing,
        hooks: RunHooks,
        run_folder: Path,
    ) -> None:
        self.devices, self.site, self.plan, self.archive, self.run_folder = (
            devices,
            site,
            plan,
            Path(archive),
            Path(run_folder),
        )
        self.processing, self.hooks = processing, hooks
        self.state = RunState.READY
        self.current: PlannedPose | None = None
        self.setting_up: tuple[str, float] = ("", 0.0)

    def pending(self) -> list[PlannedPose]:
        """The poses not yet in the archive, in the order they will be taken."""
        done = recorded_poses(self.archive, self.plan.run_id)
        return [p for p in self.plan.ordered() if p.index not in done]

    def run(self) -> RunSummary:
        """Take every pending pose; RunPaused if the run had to stop before the end.

        For each station the operator moves the platform and confirms it (the
        ``confirm_platform`` hook; not again for the next lift height where the platform
        already stands, since it has not moved), the lift moves, and each pose not yet in the
        archive is taken (:func:`cell.run.measurement.take_pose`: check again, move, settle,
        capture, decode, colour, write). A pose that fails (refused by the check, refused by the
        controller, nothing decoded) is recorded as failed and skipped. A protective stop or a
        device that stops answering pauses the run (:class:`RunPaused`, saying what to do).
        However the run ends, lights and projector are off and the arm and lift stopped."""
        pending = self.pending()
        summary = RunSummary(already_done=len(self.plan.poses) - len(pending))
        self._done, self._total = 0, len(pending)
        try:
            for station in self.plan.stations:
                self._run_station(station, summary)
            self.state = RunState.FINISHED
        except (ProtectiveStopError, DeviceError) as exc:
            self.state = RunState.PAUSED
            where = (
                self.current.label
                if self.current
                else f"the set-up of {self.setting_up[0]} at lift {self.setting_up[1]:.0f} mm"
            )
            raise RunPaused(
                f"run {self.plan.run_id} paused at {where}: {exc}. "
                f"Make the cell safe and clear the fault, then run the same command with --resume "
                f"(measurements already written are kept)."
            ) from exc
        finally:
            self.devices.make_safe()
            if self.state not in (RunState.FINISHED, RunState.PAUSED):
                self.state = RunState.STOPPED
        return summary

    def _run_station(self, station: tuple[str, float], summary: RunSummary) -> None:
        """The station's pending poses; then, if it has no manual poses yet, those the
        ``queue_manual`` hook asks for (saved in a new plan revision first), and those. The
        operator is asked to move the platform only if there is something to take."""
        pending = [p for p in self.pending() if p.station == station]
        queue = self.hooks.queue_manual is not None and not any(
            p.station == station and p.kind == "manual" for p in self.plan.poses
        )
        if pending:
            self._set_up(station)
            self._take_all(pending, summary)
        if not queue:
            return
        assert self.hooks.queue_manual is not None  # ``queue`` is true only with a hook
        queued = self.hooks.queue_manual(station, self.plan)
        if queued:
            self.plan = self.plan.with_manual(queued)
            self.plan.save(self.run_folder)
            self._total += len(queued)
            if not pending:
                self._set_up(station)
            self._take_all([p for p in self.pending() if p.station == station], summary)

    def _take_all(self, poses: list[PlannedPose], summary: RunSummary) -> None:
        for pose in poses:
            self._take(pose, summary)
            self._done += 1
            if self.hooks.progress:
                self.hooks.progress(self._done, self._total, pose.label)

    def _set_up(self, key: tuple[str, float]) -> None:
        self.current, self.setting_up = None, key
        station = station_of(self.site, self.plan.section, key)
        here, wanted = (
            self.devices.platform.position(),
            PlatformPosition(station.spot.name, station.wall.T_room_platform(station.spot)),
        )
        if (
            here is None
            or here.name != wanted.name
            or not np.array_equal(here.T_room_platform, wanted.T_room_platform)
        ):
            self._confirm_platform(station, wanted)
        self.state = RunState.MOVING_LIFT
        self.devices.lift.move_to(station.lift_height_mm)
        logger.info(
            "station %s at lift %.0f mm (reported %.1f mm)",
            wanted.name,
            station.lift_height_mm,
            self.devices.lift.height_mm(),
        )

    def _confirm_platform(self, station: Station, position: PlatformPosition) -> None:
        """Wait for the operator to move the platform to the station's spot (RunPaused if not)."""
        self.state = RunState.WAITING_FOR_PLATFORM
        spot = station.spot
        where = (
            (
                f"floor ({spot.floor_mm[0]:.0f}, {spot.floor_mm[1]:.0f}) mm, "
                f"heading {spot.heading_deg:.0f} deg"
            )
            if spot.floor_mm
            else (
                f"{spot.along_mm:.0f} mm along wall {station.wall.name}, "
                f"{spot.distance_mm:.0f} mm from it"
            )
        )
        if not self.hooks.confirm_platform(spot.name, where):
            self.state = RunState.PAUSED
            raise RunPaused(
                f"run {self.plan.run_id}: the operator did not confirm platform position "
                f"{spot.name}; nothing was moved. Run the same command with --resume when the "
                "platform stands there."
            )
        self.devices.platform.confirm_position(position)

    def _take(self, pose: PlannedPose, summary: RunSummary) -> None:
        self.state, self.current = RunState.MEASURING, pose
        if self.hooks.before_pose:
            self.hooks.before_pose(pose)
        station = station_of(self.site, self.plan.section, pose.station)
        try:
            folder, record = take_pose(
                self.devices, station, self.plan, pose, self.archive, self.processing
            )
        except PoseFailed as failure:
            folder, record = failure.folder, failure.record
            summary.failed[pose.index] = failure.reason
            logger.warning("%s failed and was skipped: %s", pose.label, failure.reason)
        else:
            summary.written.append(folder)
        if self.hooks.after_pose:
            self.hooks.after_pose(pose, folder, record)
