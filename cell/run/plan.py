"""A section's run as data: every pose to take, in order, frozen, validated and saved. Each pose
is the head's target in the room frame, checked again before the arm moves to it.
"""

from __future__ import annotations

from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import cast

import numpy as np

from cell.archive.store import ArchiveError
from headdriver.json_files import read_json, write_json_atomic

FORMAT_NAME = "scancell-run-plan"
FORMAT_VERSION = 1
PLAN_FILE = "plan.json"
MEASUREMENT_S = 15.0
"""A measurement's time at full resolution (move excluded), for the estimate."""
MOVE_S = 6.0
"""A move between neighbouring poses with settling, for the estimate."""
LIFT_MOVE_S = 60.0


class RunError(ValueError):
    """A run cannot be planned or started as asked; the message says why and what to do."""


@dataclass(frozen=True)
class PlannedPose:
    """One pose of a run: ``index`` its place in the plan (0-based, never reused), the
    station it belongs to, ``kind`` "auto" or "manual", ``T_room_head`` (4, 4) mm the head's
    target in the room frame, ``joints_rad`` (6,) as planned (the reference for the check
    before moving), ``spot_mm`` (u, v) on the section where it aims. The pose is kept as the
    head's room target because the engine checks it again against where the platform and the
    lift really stand before it moves (:mod:`cell.run.engine`)."""

    index: int
    platform_position: str
    lift_height_mm: float
    kind: str
    label: str
    T_room_head: np.ndarray = field(repr=False)
    joints_rad: tuple[float, ...] = field(repr=False)
    spot_mm: tuple[float, float]

    def __post_init__(self) -> None:
        if self.kind not in ("auto", "manual"):
            raise ValueError(f"{self.label}: a pose is 'auto' or 'manual', not {self.kind!r}")
        T = np.array(self.T_room_head, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or not np.allclose(T[3], [0, 0, 0, 1]):
            raise ValueError(f"{self.label}: T_room_head must be a finite 4x4 rigid transform")
        T.flags.writeable = False
        object.__setattr__(self, "T_room_head", T)
        if len(self.joints_rad) != 6:
            raise ValueError(f"{self.label}: joints_rad must hold six joint angles")

    @property
    def station(self) -> tuple[str, float]:
        return self.platform_position, self.lift_height_mm

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "platform_position": self.platform_position,
            "lift_height_mm": self.lift_height_mm,
            "kind": self.kind,
            "label": self.label,
            "T_room_head": self.T_room_head.tolist(),
            "joints_rad": list(self.joints_rad),
            "spot_mm": list(self.spot_mm),
        }

    @classmethod
    def from_dict(cls, data: dict) -> PlannedPose:
        return cls(
            int(data["index"]),
            str(data["platform_position"]),
            float(data["lift_height_mm"]),
            str(data["kind"]),
            str(data["label"]),
            np.asarray(data["T_room_head"], dtype=float),
            tuple(float(q) for q in data["joints_rad"]),
            (float(data["spot_mm"][0]), float(data["spot_mm"][1])),
        )


@dataclass(frozen=True)
class RunPlan:
    """The poses of one section's run, in the order they are taken: per station (platform
    position and lift height, in the site file's order) its automatic poses
    (:func:`cell.run.campaign.plan_section`), then the queued manual ones; ``run_id`` names the
    run's folder. Saved as ``plan.json`` there; it can estimate its own duration and be printed
    as a dry run without moving anything."""

    run_id: str
    site: str
    section: str
    created_utc: str
    hand_eye_id: str | None
    poses: tuple[PlannedPose, ...]
    windows: tuple[tuple[str, float, tuple[float, float, float, float]], ...] = ()
    """Each station's assigned window (platform position, lift height, (u0, u1, v0, v1) mm of
    the section): the area its coverage is measured on."""
    revision: int = 1
    fill_holes: int = 0
    """At most this many manual poses per station for the holes its automatic poses left
    (kept with the plan, so that a resumed run does what the started one was asked to)."""

    def __post_init__(self) -> None:
        indices = [p.index for p in self.poses]
        if len(set(indices)) != len(indices):
            raise ValueError(f"run {self.run_id}: pose indices must be unique")

    @property
    def stations(self) -> list[tuple[str, float]]:
        """(platform position, lift height) in the order the run visits them."""
        return list(dict.fromkeys(p.station for p in self.poses))

    def window(self, station: tuple[str, float]) -> tuple[float, float, float, float]:
        """The assigned window (u0, u1, v0, v1) mm of ``station``."""
        for name, height, window in self.windows:
            if (name, height) == tuple(station):
                return window
        raise KeyError(f"run {self.run_id}: no station {station[0]} at lift {station[1]:.0f} mm")

    def ordered(self) -> list[PlannedPose]:
        """Every pose in the order taken: by station, automatic before manual, then by index."""
        rank = {station: k for k, station in enumerate(self.stations)}
        return sorted(self.poses, key=lambda p: (rank[p.station], p.kind != "auto", p.index))

    def with_manual(self, poses: list[PlannedPose]) -> RunPlan:
        """A new revision with ``poses`` queued (their indices renumbered after the last)."""
        start = max((p.index for p in self.poses), default=-1) + 1
        queued = tuple(replace(p, index=start + k, kind="manual") for k, p in enumerate(poses))
        return replace(self, poses=self.poses + queued, revision=self.revision + 1)

    def estimate_s(
        self, done: AbstractSet[int] = frozenset(), *, measurement_s: float = MEASUREMENT_S
    ) -> float:
        """Seconds left for the poses not in ``done``: moves, measurements, one lift move per
        station."""
        left = [p for p in self.poses if p.index not in done]
        return len(left) * (measurement_s + MOVE_S) + LIFT_MOVE_S * len({p.station for p in left})

    def to_dict(self) -> dict:
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "run_id": self.run_id,
            "site": self.site,
            "section": self.section,
            "created_utc": self.created_utc,
            "hand_eye_id": self.hand_eye_id,
            "revision": self.revision,
            "fill_holes": self.fill_holes,
            "poses": [p.to_dict() for p in self.poses],
            "windows": [
                {"platform_position": n, "lift_height_mm": h, "window_mm": list(w)}
                for n, h, w in self.windows
            ],
        }

    def save(self, folder: Path) -> Path:
        """Write ``folder/plan.json`` atomically (a later revision replaces the earlier)."""
        Path(folder).mkdir(parents=True, exist_ok=True)
        return write_json_atomic(Path(folder) / PLAN_FILE, self.to_dict())

    @classmethod
    def load(cls, folder: Path) -> RunPlan:
        """The plan in ``folder``; ArchiveError naming the file if it is missing or damaged."""
        path = Path(folder) / PLAN_FILE
        data = read_json(
            path,
            ArchiveError,
            missing="not there: this is not a run folder",
            damaged="the run cannot resume; start it again",
        )
        if data.get("format") != FORMAT_NAME or data.get("version") != FORMAT_VERSION:
            raise ArchiveError(f"{path}: not a scancell run plan version {FORMAT_VERSION}")
        try:
            poses = tuple(PlannedPose.from_dict(p) for p in data["poses"])
            windows = tuple(
                (
                    str(w["platform_position"]),
                    float(w["lift_height_mm"]),
                    # cast: the count is not checked; a window of another count loads as it is
                    cast(
                        "tuple[float, float, float, float]",
                        tuple(float(x) for x in w["window_mm"]),
                    ),
                )
                for w in data.get("windows", [])
            )
            return cls(
                str(data["run_id"]),
                str(data["site"]),
                str(data["section"]),
                str(data["created_utc"]),
                data.get("hand_eye_id"),
                poses,
                windows,
                int(data.get("revision", 1)),
                int(data.get("fill_holes", 0)),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ArchiveError(
                f"{path}: damaged run plan ({exc}); the run cannot resume; start it again"
            ) from None


def new_run_id(section: str, when: datetime | None = None) -> str:
    """``YYYYMMDD_HHMMSS_<section>`` (UTC)."""
    return f"{(when or datetime.now(UTC)).astimezone(UTC).strftime('%Y%m%d_%H%M%S')}_{section}"


def dry_run_lines(plan: RunPlan) -> list[str]:
    """What the run will do, station by station, and how long it should take."""
    lines = [
        f"run {plan.run_id}: section {plan.section}, {len(plan.poses)} poses, "
        f"about {plan.estimate_s() / 60:.0f} min"
    ]
    for name, height in plan.stations:
        poses = [p for p in plan.poses if p.station == (name, height)]
        manual = sum(p.kind == "manual" for p in poses)
        lines.append(
            f"  {name} at lift {height:.0f} mm: {len(poses) - manual} automatic, {manual} manual"
        )
    return lines
