"""`cell run SITE --section NAME`: a section's run folder, its plan, resuming, and the report.
A run without a ``finished`` event is unfinished, and starting another while one is unfinished
is refused unless asked for (``--new``).
"""

from __future__ import annotations

import json
import os
from datetime import UTC, datetime
from pathlib import Path

from cell.archive.store import ArchiveError, read_record
from cell.run.coverage import station_coverage
from cell.run.engine import recorded_poses
from cell.run.plan import RunPlan
from cell.site.model import Site
from headdriver.json_files import write_json_atomic

RUNS = "runs"
EVENTS = "events.jsonl"


def run_folder(archive: Path, run_id: str) -> Path:
    """``ARCHIVE/runs/<run id>/``: ``plan.json`` (its revisions replace it atomically),
    ``events.jsonl`` (started, paused, resumed, finished; appended and synced) and, at the end,
    ``report.json``. The run's measurements live in the archive's dated tree, each naming the
    run and its plan index."""
    return Path(archive) / RUNS / run_id


def log_event(folder: Path, event: str, **details: object) -> None:
    """Append one event line to the run's journal and sync it to disk."""
    line = json.dumps(
        {"event": event, "utc": datetime.now(UTC).isoformat(timespec="seconds"), **details}
    )
    with open(Path(folder) / EVENTS, "a") as handle:
        handle.write(line + "\n")
        handle.flush()
        os.fsync(handle.fileno())


def events(folder: Path) -> list[dict]:
    """The run's journal (a line cut off by a crash is ignored)."""
    path = Path(folder) / EVENTS
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def unfinished_runs(archive: Path, section: str) -> list[Path]:
    """Run folders of ``section`` without a finished event, newest first."""
    root = Path(archive) / RUNS
    folders = (
        sorted((p for p in root.iterdir() if (p / "plan.json").is_file()), reverse=True)
        if root.is_dir()
        else []
    )
    return [
        f
        for f in folders
        if RunPlan.load(f).section == section
        and not any(e["event"] == "finished" for e in events(f))
    ]


def resumable(archive: Path, section: str) -> tuple[RunPlan, Path]:
    """The newest unfinished run of ``section`` (what ``--resume`` takes); ArchiveError saying
    so where there is none."""
    found = unfinished_runs(archive, section)
    if not found:
        raise ArchiveError(
            f"{archive}: no unfinished run of section {section} to resume; "
            "start one without --resume"
        )
    return RunPlan.load(found[0]), found[0]


def refuse_if_unfinished(archive: Path, section: str) -> None:
    """ArchiveError if ``section`` has an unfinished run (resume it, or say --new), so that two
    half runs do not pile up unnoticed."""
    found = unfinished_runs(archive, section)
    if found:
        plan = RunPlan.load(found[0])
        done = len(recorded_poses(archive, plan.run_id))
        raise ArchiveError(
            f"run {plan.run_id} of section {section} is unfinished "
            f"({done} of {len(plan.poses)} poses in the archive): "
            "continue it with --resume, or start another with --new"
        )


def run_report(archive: Path, site: Site, plan: RunPlan) -> dict:
    """Per station: coverage after the automatic poses and after all, holes, counts; and
    the run's totals (failures by cause, measurements, timings)."""
    folders = recorded_poses(archive, plan.run_id)
    records = {index: read_record(folder) for index, folder in folders.items()}
    stations = []
    for station in plan.stations:
        auto, _ = station_coverage(archive, site, plan, station, kinds=("auto",))
        both, _ = station_coverage(archive, site, plan, station)
        poses = [p for p in plan.poses if p.station == station]
        stations.append(
            {
                "platform_position": station[0],
                "lift_height_mm": station[1],
                "window_mm": list(plan.window(station)),
                "coverage_auto": round(auto.fraction, 4),
                "coverage": round(both.fraction, 4),
                "holes_left": len(both.holes),
                "largest_hole_mm2": both.holes[0].area_mm2 if both.holes else 0.0,
                "automatic": sum(p.kind == "auto" for p in poses),
                "manual": sum(p.kind == "manual" for p in poses),
            }
        )
    failures = {i: r.get("failure", "") for i, r in records.items() if r["status"] == "failed"}
    causes = [r.get("failure_cause", "") for r in records.values() if r["status"] == "failed"]
    timings = [r["timings"] for r in records.values() if r["status"] == "ok"]
    return {
        "run_id": plan.run_id,
        "section": plan.section,
        "stations": stations,
        "measurements": sum(r["status"] == "ok" for r in records.values()),
        "failed": len(failures),
        "failures": {str(i): f for i, f in failures.items()},
        "ik_failures": sum(
            c in ("out_of_reach", "joint_limits", "controller_refused") for c in causes
        ),
        "clearance_violations": sum(c == "clearance" for c in causes)
        + sum(
            r.get("checked", {}).get("min_clearance_mm", float("inf")) < site.safety.clearance_mm
            for r in records.values()
        ),
        "pending": len(plan.poses) - len(records),
        "mean_timings_s": {
            k: round(sum(t[k] for t in timings) / len(timings), 2)
            for k in (timings[0] if timings else {})
        },
    }


def save_report(folder: Path, report: dict) -> Path:
    return write_json_atomic(Path(folder) / "report.json", report)
