"""`cell plan SITE --dry-run`: every section of a site planned, so a team can quote a room.

A section is shared among its stations (each platform position at each lift height): the
platform positions split it at the midpoints between their reach along the axis where
their reach differs most (along a wall; across a ceiling as the positions lie), the lift
heights split the other axis (up a wall) at the midpoints between theirs, each share
reaching past a split by half the overlap neighbours need, so that stations overlap too. Each station is planned within its share
(:func:`planning.station_plan.plan_station`: 25 checked poses). The section's planned
coverage is the union of the stations' footprints; what no station covers is reported, so
the site file can get another lift height or platform position. Durations add the stations'
moves and measurements, a lift move between heights and the operator's move between
platform positions (:class:`CampaignAssumptions`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cell.hand_eye_file import HandEyeCalibration
from cell.positioning import Station
from cell.site import Section, Site, Wall
from cell.station_planning import head_field, nominal_T_room_base, section_patch, station_context
from planning.footprint import footprints
from planning.kinematics import ArmKinematics
from planning.station_plan import StationPlan, plan_station
from planning.view_plan import PlanSettings, reach_grid, reach_spots


@dataclass(frozen=True)
class CampaignAssumptions:
    """What a quote assumes beyond the plan itself: the operator's move of the platform to the
    next position (levelled, confirmed), a lift move, a working day, and what a measurement
    stores (points as measured at full resolution, 11.5 M on the demo section, rounded up; x,
    y, z, normal, CIELab float32 and a float32 quality: 40 bytes a point)."""

    platform_move_s: float = 900.0
    lift_move_s: float = 60.0
    hours_per_day: float = 8.0
    points_per_measurement: float = 12e6
    bytes_per_point: int = 40


@dataclass(frozen=True)
class StationResult:
    """One station's plan within its share of the section."""

    section: str
    platform_position: str
    lift_height_mm: float
    share_mm: tuple[float, float, float, float]
    plan: StationPlan


def _boundaries(centres: list[float], low: float, high: float, margin: float) -> list[tuple[float, float]]:
    """Shares of [low, high] split at the midpoints between sorted ``centres``, in their order;
    each reaches ``margin`` past a split, so that neighbouring stations overlap by twice it."""
    order = np.argsort(centres)
    cuts = [low] + [(centres[a] + centres[b]) / 2 for a, b in zip(order[:-1], order[1:])] + [high]
    shares = [(0.0, 0.0)] * len(centres)
    for rank, k in enumerate(order):
        shares[k] = (cuts[rank] - (margin if rank > 0 else 0.0), cuts[rank + 1] + (margin if rank < len(order) - 1 else 0.0))
    return shares


def plan_section(site: Site, wall: Wall, section: Section, kinematics: ArmKinematics, hand_eye: HandEyeCalibration | None,
                 settings: PlanSettings) -> tuple[list[StationResult], float]:
    """Every station of ``section`` planned in its share, and the section's planned coverage."""
    stations = {(spot.name, height): Station(site, wall, section, spot, height)
                for spot in section.platform_positions for height in section.lift_heights_mm}
    reach, centres = {}, {}
    for key, station in stations.items():
        T_room_base = nominal_T_room_base(station)
        reach[key] = reach_grid(section_patch(station, T_room_base), station_context(station, T_room_base, kinematics, hand_eye),
                                head_field(), settings.reach_step_mm)
        spots = reach_spots(section_patch(station, T_room_base), reach[key])
        centres[key] = spots.mean(axis=0) if len(spots) else np.array([np.nan, np.nan])
    by_spot = {s.name: np.nanmean([centres[(s.name, h)] for h in section.lift_heights_mm], axis=0) for s in section.platform_positions}
    by_height = {h: np.nanmean([centres[(s.name, h)] for s in section.platform_positions], axis=0) for h in section.lift_heights_mm}
    spread = np.ptp(np.array(list(by_spot.values())), axis=0) if len(by_spot) > 1 else np.zeros(2)
    spot_axis = int(np.argmax(spread)) if len(by_spot) > 1 else 0  # platform positions split where they differ most
    field = head_field()
    sizes, margins = section.size_mm, (settings.min_overlap / 2 * field.width_mm, settings.min_overlap / 2 * field.height_mm)
    spot_share = dict(zip(by_spot, _boundaries([float(c[spot_axis]) for c in by_spot.values()], 0.0, sizes[spot_axis], margins[spot_axis])))
    other = 1 - spot_axis
    height_share = dict(zip(by_height, _boundaries([float(c[other]) for c in by_height.values()], 0.0, sizes[other], margins[other])))
    results, union = [], None
    for (name, height), station in stations.items():
        T_room_base = nominal_T_room_base(station)
        patch, context = section_patch(station, T_room_base), station_context(station, T_room_base, kinematics, hand_eye)
        share = (*spot_share[name], *height_share[height]) if spot_axis == 0 else (*height_share[height], *spot_share[name])
        plan = plan_station(patch, head_field(), context, settings=settings, share_mm=share, reach=reach[(name, height)])
        _, prints = footprints(patch, [p.T_base_flange @ context.T_flange_head for p in plan.poses], head_field(),
                               step_mm=settings.raster_mm)
        covered = prints.any(axis=0)
        union = covered if union is None else union | covered
        results.append(StationResult(section.name, name, height, share, plan))
    return results, float(union.mean()) if union is not None else 0.0


def plan_campaign(site: Site, kinematics: ArmKinematics, hand_eye: HandEyeCalibration | None = None, *,
                  settings: PlanSettings = PlanSettings(), assumptions: CampaignAssumptions = CampaignAssumptions(),
                  progress: Callable[[int, int, str], None] | None = None) -> dict:
    """The whole site's plan and quote (JSON-ready)."""
    sections = [(wall, section) for wall in site.planes for section in wall.sections]
    out, stations_total, measurements, scanning_s = [], 0, 0, 0.0
    for k, (wall, section) in enumerate(sections):
        results, coverage = plan_section(site, wall, section, kinematics, hand_eye, settings)
        measurements += sum(len(r.plan.poses) for r in results)
        scanning_s += sum(r.plan.duration_s for r in results) + assumptions.lift_move_s * len(results)
        scanning_s += assumptions.platform_move_s * len(section.platform_positions)
        stations_total += len(results)
        out.append(_section_record(wall, section, results, coverage))
        if progress:
            progress(k + 1, len(sections), section.name)
    data_gb = measurements * assumptions.points_per_measurement * assumptions.bytes_per_point / 1e9
    return {"site": site.name, "sections": out, "stations": stations_total, "measurements": measurements,
            "scanning_hours": round(scanning_s / 3600, 2), "days": round(scanning_s / 3600 / assumptions.hours_per_day, 2),
            "data_gb": round(data_gb, 1), "hours_per_day": assumptions.hours_per_day}


def _section_record(wall: Wall, section: Section, results: list[StationResult], coverage: float) -> dict:
    return {"section": section.name, "wall": wall.name, "size_mm": list(section.size_mm), "planned_coverage": round(coverage, 4),
            "platform_positions": [s.name for s in section.platform_positions], "lift_heights_mm": list(section.lift_heights_mm),
            "stations": [{"platform_position": r.platform_position, "lift_height_mm": r.lift_height_mm,
                          "share_mm": [round(v, 1) for v in r.share_mm], "window_mm": [round(v, 1) for v in r.plan.assigned_mm],
                          "poses": len(r.plan.poses), "refused": list(r.plan.refused), "coverage_of_window": round(r.plan.coverage, 4),
                          "neighbour_overlap": round(r.plan.neighbour_overlap, 3), "duration_s": round(r.plan.duration_s, 1)}
                         for r in results]}
