"""A run's plan as data: saved and read back whole (poses, windows, revision, what to do
about holes), manual poses queued as a new revision, damaged files refused."""

from __future__ import annotations

import numpy as np
import pytest

from cell.archive.store import ArchiveError
from cell.run.plan import PlannedPose, RunPlan


def _pose(index: int, kind: str = "auto") -> PlannedPose:
    T = np.eye(4)
    T[:3, 3] = [1000.0 + 150 * index, 2700.0, 900.0]
    return PlannedPose(
        index,
        "P1",
        700.0,
        kind,
        f"P1 lift 700 {kind} {index + 1}",
        T,
        (0.1 * index, -1.5, 1.5, -1.5, -1.5, 0.0),
        (150.0 * index, 90.0),
    )


def _plan() -> RunPlan:
    return RunPlan(
        "20261218_140509_north-panel-A",
        "sites/demo-cabinet.toml",
        "north-panel-A",
        "2026-12-18T14:05:09+00:00",
        None,
        (_pose(0), _pose(1)),
        (("P1", 700.0, (0.0, 1200.0, 0.0, 523.0)),),
        fill_holes=3,
    )


def test_a_plan_reads_back_whole(tmp_path) -> None:
    plan = _plan()
    loaded = RunPlan.load(plan.save(tmp_path).parent)
    assert loaded.to_dict() == plan.to_dict() and loaded.fill_holes == 3
    assert np.array_equal(loaded.poses[1].T_room_head, plan.poses[1].T_room_head)
    assert loaded.window(("P1", 700.0)) == (0.0, 1200.0, 0.0, 523.0)


def test_manual_poses_come_after_the_automatic_ones_in_a_new_revision(tmp_path) -> None:
    plan = _plan().with_manual([_pose(-1, "manual")])
    assert (
        plan.revision == 2
        and [p.index for p in plan.poses] == [0, 1, 2]
        and plan.poses[2].kind == "manual"
    )
    assert [p.kind for p in plan.ordered()] == ["auto", "auto", "manual"] and plan.fill_holes == 3
    assert plan.estimate_s() > plan.estimate_s({0, 1}) > 0


def test_damaged_plans_are_refused(tmp_path) -> None:
    (tmp_path / "plan.json").write_text("{not json")
    with pytest.raises(ArchiveError, match="not valid JSON"):
        RunPlan.load(tmp_path)
    (tmp_path / "plan.json").write_text(
        '{"format": "scancell-run-plan", "version": 1, "poses": [{"index": 0}]}'
    )
    with pytest.raises(ArchiveError, match="damaged run plan"):
        RunPlan.load(tmp_path)
    with pytest.raises(ValueError, match="rigid transform"):
        PlannedPose(0, "P1", 700.0, "auto", "bad", np.zeros((4, 4)), (0.0,) * 6, (0.0, 0.0))
