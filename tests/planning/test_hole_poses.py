"""Proposals for coverage holes on the demo section: a hole that was in view gets a tilted
pose, one that was not a straight one, each aimed at the hole and checked."""

from __future__ import annotations

import numpy as np
import pytest

from cell.pose.positioning import Station
from cell.pose.stations import head_field, nominal_T_room_base, section_patch, station_context
from planning.coverage import measured_coverage
from planning.footprint import aim
from planning.hole_poses import propose_hole_poses
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics
from planning.view_plan import facing_pose


@pytest.fixture(scope="module")
def setting(demo_site):  # type: ignore[no-untyped-def]
    station = Station.first_of(demo_site, "north-panel-A")
    T_room_base = nominal_T_room_base(station)
    return section_patch(station, T_room_base), station_context(
        station, T_room_base, ArmKinematics(UR10E_DH, UR10E_LIMITS), None
    )


def _points(patch, u0, u1, v0, v1, spacing=1.0) -> np.ndarray:  # type: ignore[no-untyped-def]
    u, v = np.meshgrid(np.arange(u0, u1, spacing), np.arange(v0, v1, spacing))
    return patch.point(0.0, 0.0) + u.reshape(-1, 1) * patch.u_axis + v.reshape(-1, 1) * patch.v_axis


def test_a_shadowed_hole_gets_a_tilted_pose_and_an_unseen_one_a_straight_pose(setting) -> None:
    patch, context = setting
    measured = facing_pose(patch.point(400.0, 400.0), patch.normal, patch.u_axis, distance_mm=500.0)
    cloud = _points(patch, 0, 1200, 0, 1000)
    keep = ~(
        (np.abs(((cloud - patch.point(400, 400)) @ patch.u_axis)) < 10)
        & (np.abs((cloud - patch.point(400, 400)) @ patch.v_axis) < 10)
    )
    keep &= ~(
        ((cloud - patch.point(0, 0)) @ patch.u_axis > 900)
        & ((cloud - patch.point(0, 0)) @ patch.v_axis > 800)
    )
    coverage = measured_coverage(patch, [cloud[keep]], window_mm=(0.0, 1000.0, 0.0, 900.0))
    proposals = propose_hole_poses(coverage, patch, [measured], context, head_field())
    assert len(proposals) == 2
    by_seen = {p.seen_before: p for p in proposals}
    assert by_seen[True].tilt_deg != (0.0, 0.0) and by_seen[False].tilt_deg == (0.0, 0.0)
    for proposal in proposals:
        assert proposal.pose is not None
        T = proposal.pose.T_base_flange @ context.T_flange_head
        assert np.allclose(aim(patch, T), proposal.hole.centre_mm, atol=1e-6)


def test_small_holes_get_no_pose(setting) -> None:
    patch, context = setting
    cloud = _points(patch, 0, 1200, 0, 1000)
    pin = (np.abs((cloud - patch.point(600, 500)) @ patch.u_axis) < 2) & (
        np.abs((cloud - patch.point(600, 500)) @ patch.v_axis) < 2
    )
    coverage = measured_coverage(patch, [cloud[~pin]])
    assert coverage.holes and propose_hole_poses(coverage, patch, [], context, head_field()) == []


def test_a_hole_long_along_v_is_looked_at_across_its_long_side_first() -> None:
    from planning.coverage import Hole
    from planning.hole_poses import tilts_for

    beside_a_vertical_step = Hole((1175.0, 412.0), 440.0, (1174.0, 1176.0, 302.0, 522.0))
    under_a_horizontal_one = Hole((600.0, 100.0), 400.0, (500.0, 700.0, 99.0, 101.0))
    assert tilts_for(beside_a_vertical_step)[:2] == ((0.0, 20.0), (0.0, -20.0))
    assert tilts_for(under_a_horizontal_one)[:2] == ((20.0, 0.0), (-20.0, 0.0))
    assert sorted(tilts_for(beside_a_vertical_step)) == sorted(tilts_for(under_a_horizontal_one))
