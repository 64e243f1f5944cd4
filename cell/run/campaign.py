"""`cell plan SITE --dry-run`: every section of a site planned, station by station, so a team
can quote a room. What no station covers is reported, so that the site file can get another
lift height or platform position.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.pose.positioning import Station
from cell.pose.stations import head_field, nominal_T_room_base, section_patch, station_context
from cell.site.model import Section, Site, Wall
from planning.kinematics import ArmKinematics
from planning.station_plan import StationPlan, plan_station
from planning.view_plan import PlanSettings, reach_grid, reach_spots


@dataclass(frozen=True)
class CampaignAssumptions:
    """What a quote assumes beyond the plan itself: the operator's move of the platform to the
    next position (levelled, confirmed), a lift move, a working day, and what a measurement
    stores (points as measured at full resolution on the demo section, rounded up; x, y, z,
    normal, CIELab float32 and a float32 quality: 40 bytes a point)."""

    platform_move_s: float = 900.0
    lift_move_s: float = 60.0
    hours_per_day: float = 8.0
    points_per_measurement: float = 12e6
    bytes_per_point: int = 40


@dataclass(frozen=True)
class StationResult:
    """One station's plan within its share of the section (None, with ``reason``, where
    nothing of the section is in its reach)."""

    section: str
    platform_position: str
    lift_height_mm: float
    share_mm: tuple[float, float, float, float] | None
    plan: StationPlan | None
    reason: str = ""


def _boundaries(
    centres: list[float], low: float, high: float, margin: float
) -> list[tuple[float, float]]:
    """Shares of [low, high] split at the midpoints between sorted ``centres``, in their order;
    each reaches ``margin`` past a split, so that neighbouring stations overlap by twice it."""
    order = np.argsort(centres)
    cuts = (
        [low]
        + [(centres[a] + centres[b]) / 2 for a, b in zip(order[:-1], order[1:], strict=True)]
        + [high]
    )
    shares = [(0.0, 0.0)] * len(centres)
    for rank, k in enumerate(order):
        shares[k] = (
            cuts[rank] - (margin if rank > 0 else 0.0),
            cuts[rank + 1] + (margin if rank < len(order) - 1 else 0.0),
        )
    return shares


def _mean_centres(centres: dict, keys: list, index: int) -> dict:
    """The mean reach centre (2,) of each key (a platform position, index 0 of a station's
    key; or a lift height, index 1) over the stations that reach the section at all."""
    out = {}
    for key in keys:
        found = [c for station, c in centres.items() if station[index] == key]
        if found:
            out[key] = np.mean(found, axis=0)
    return out


def _shares(section: Section, centres: dict, settings: PlanSettings) -> dict:
    """Each reaching station's share (u0, u1, v0, v1) of the section. The platform positions
    split it at the midpoints between their reach along the axis where their reach differs most
    (along a wall; across a ceiling as the positions lie), the lift heights split the other axis
    (up a wall) at the midpoints between theirs, each share reaching past a split by half the
    overlap neighbours need, so that stations overlap too."""
    by_spot = _mean_centres(centres, [s.name for s in section.platform_positions], 0)
    by_height = _mean_centres(centres, list(section.lift_heights_mm), 1)
    spot_axis = (
        int(np.argmax(np.ptp(np.array(list(by_spot.values())), axis=0))) if len(by_spot) > 1 else 0
    )
    field = head_field()
    sizes, margins = (
        section.size_mm,
        (settings.min_overlap / 2 * field.width_mm, settings.min_overlap / 2 * field.height_mm),
    )
    along = dict(
        zip(
            by_spot,
            _boundaries(
                [float(c[spot_axis]) for c in by_spot.values()],
                0.0,
                sizes[spot_axis],
                margins[spot_axis],
            ),
            strict=True,
        )
    )
    other = 1 - spot_axis
    up = dict(
        zip(
            by_height,
            _boundaries(
                [float(c[other]) for c in by_height.values()], 0.0, sizes[other], margins[other]
            ),
            strict=True,
        )
    )
    return {
        (name, height): (*along[name], *up[height])
        if spot_axis == 0
        else (*up[height], *along[name])
        for name, height in centres
    }


def plan_section(
    site: Site,
    wall: Wall,
    section: Section,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None,
    settings: PlanSettings,
) -> tuple[list[StationResult], float]:
    """Every station of ``section`` planned in its share (:func:`_shares`;
    :func:`planning.station_plan.plan_station`: at most ``settings.max_poses`` checked poses),
    and the section's planned coverage: the union of the stations' footprints."""
    stations = {
        (spot.name, height): Station(site, wall, section, spot, height)
        for spot in section.platform_positions
        for height in section.lift_heights_mm
    }
    views = {
        key: (
            section_patch(station, nominal_T_room_base(station)),
            station_context(station, nominal_T_room_base(station), kinematics, hand_eye),
        )
        for key, station in stations.items()
    }
    reach = {
        key: reach_grid(patch, context, head_field(), settings.reach_step_mm)
        for key, (patch, context) in views.items()
    }
    centres = {
        key: reach_spots(views[key][0], grid).mean(axis=0)
        for key, grid in reach.items()
        if grid.any()
    }
    shares = _shares(section, centres, settings)
    results, union = [], np.zeros(0, dtype=bool)
    for (name, height), (patch, context) in views.items():
        if (name, height) not in shares:
            results.append(
                StationResult(
                    section.name,
                    name,
                    height,
                    None,
                    None,
                    "nothing of the section is in reach from here",
                )
            )
            continue
        plan = plan_station(
            patch,
            head_field(),
            context,
            settings=settings,
            share_mm=shares[(name, height)],
            reach=reach[(name, height)],
        )
        union = plan.covered if not len(union) else union | plan.covered
        results.append(StationResult(section.name, name, height, shares[(name, height)], plan))
    return results, float(union.mean()) if len(union) else 0.0


def plan_campaign(
    site: Site,
    kinematics: ArmKinematics,
    hand_eye: HandEyeCalibration | None = None,
    *,
    settings: PlanSettings = PlanSettings(),
    assumptions: CampaignAssumptions = CampaignAssumptions(),
    progress: Callable[[int, int, str], None] | None = None,
) -> dict:
    """The whole site's plan and quote (JSON-ready). Durations add the stations' moves and
    measurements, a lift move between heights and the operator's move between platform
    positions (``assumptions``)."""
    sections = [(wall, section) for wall in site.planes for section in wall.sections]
    out, stations_total, measurements, scanning_s = [], 0, 0, 0.0
    for k, (wall, section) in enumerate(sections):
        results, coverage = plan_section(site, wall, section, kinematics, hand_eye, settings)
        planned = [r.plan for r in results if r.plan is not None]
        measurements += sum(len(plan.poses) for plan in planned)
        scanning_s += sum(plan.duration_s for plan in planned) + assumptions.lift_move_s * len(
            planned
        )
        scanning_s += assumptions.platform_move_s * len(section.platform_positions)
        stations_total += len(results)
        out.append(_section_record(wall, section, results, coverage))
        if progress:
            progress(k + 1, len(sections), section.name)
    data_gb = measurements * assumptions.points_per_measurement * assumptions.bytes_per_point / 1e9
    return {
        "site": site.name,
        "sections": out,
        "stations": stations_total,
        "measurements": measurements,
        "scanning_hours": round(scanning_s / 3600, 2),
        "days": round(scanning_s / 3600 / assumptions.hours_per_day, 2),
        "data_gb": round(data_gb, 1),
        "hours_per_day": assumptions.hours_per_day,
    }


def _section_record(
    wall: Wall, section: Section, results: list[StationResult], coverage: float
) -> dict:
    return {
        "section": section.name,
        "wall": wall.name,
        "size_mm": list(section.size_mm),
        "planned_coverage": round(coverage, 4),
        "platform_positions": [s.name for s in section.platform_positions],
        "lift_heights_mm": list(section.lift_heights_mm),
        "stations": [_station_record(r) for r in results],
    }


def _station_record(r: StationResult) -> dict:
    head = {"platform_position": r.platform_position, "lift_height_mm": r.lift_height_mm}
    if r.plan is None or r.share_mm is None:
        return {**head, "unreachable": r.reason, "poses": 0, "refused": [], "duration_s": 0.0}
    return {
        **head,
        "share_mm": [round(v, 1) for v in r.share_mm],
        "window_mm": [round(v, 1) for v in r.plan.assigned_mm],
        "poses": len(r.plan.poses),
        "refused": list(r.plan.refused),
        "coverage_of_window": round(r.plan.coverage, 4),
        "neighbour_overlap": round(r.plan.neighbour_overlap, 3),
        "duration_s": round(r.plan.duration_s, 1),
    }
