"""Benchmark: planning one platform position's automatic poses (issue 6: under 1 s).

Plans the demo section's first station (platform position P1, its lift height) from the site
file, as `cell plan --dry-run` will: the reach grid, the assigned window, 25 poses each
checked for reach, joint limits and clearance, their order, footprints, coverage and
duration. Planned once to load everything, then timed over five runs (the median is
``plan_s``; ``plan_max_s`` the slowest). Prints one JSON line:
``{"plan_s", "plan_max_s", "poses", "refused", "coverage", "neighbour_overlap", "duration_s"}``.
Target (2 cores): ``plan_s`` < 1.

    .venv/bin/python bench/plan.py
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from cell.pose.positioning import Station
from cell.pose.stations import plan_for
from cell.site.parse import load_site
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics

from record import publish

SITE = Path(__file__).resolve().parents[1] / "sites" / "demo-cabinet.toml"
HOME = np.array((0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0))


def main() -> None:
    station = Station.first_of(load_site(SITE), "north-panel-A")
    kinematics = ArmKinematics(UR10E_DH, UR10E_LIMITS)
    plan_for(station, kinematics, start_joints_rad=HOME)
    times = []
    for _ in range(5):
        started = time.perf_counter()
        plan = plan_for(station, kinematics, start_joints_rad=HOME)
        times.append(time.perf_counter() - started)
    publish(
        "plan",
        {
            "plan_s": round(statistics.median(times), 3),
            "plan_max_s": round(max(times), 3),
            "poses": len(plan.poses),
            "refused": len(plan.refused),
            "coverage": round(plan.coverage, 4),
            "neighbour_overlap": round(plan.neighbour_overlap, 3),
            "duration_s": round(plan.duration_s, 1),
        },
    )


if __name__ == "__main__":
    main()
