"""Planning one station's automatic poses: 25 checked poses spread over the part of the
section in reach, neighbours overlapping by at least 25 %, in an order that moves the arm
least; footprints and coverage on known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from cell.pose.chain import T_flange_head_of
from cell.pose.positioning import Station
from cell.pose.stations import head_field, nominal_T_room_base, plan_for, section_patch
from planning.footprint import HeadField, SurfacePatch, footprint, footprints, overlap
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics
from planning.safety import CheckedPose, PoseRejected
from planning.station_plan import grid_neighbours, move_s
from planning.view_plan import PlanSettings, facing_pose, row_counts

KINEMATICS = ArmKinematics(UR10E_DH, UR10E_LIMITS)
HOME = np.array((0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0))


@pytest.fixture(scope="module")
def station(demo_site) -> Station:
    return Station.first_of(demo_site, "north-panel-A")


@pytest.fixture(scope="module")
def plan(station):  # type: ignore[no-untyped-def]
    return plan_for(station, KINEMATICS, start_joints_rad=HOME)


def test_25_checked_poses_cover_the_assigned_window(plan) -> None:
    assert len(plan.poses) == 25 and not plan.refused
    assert all(isinstance(p, CheckedPose) and p.min_clearance_mm >= 150.0 for p in plan.poses)
    assert plan.coverage > 0.999


def test_neighbours_overlap_by_at_least_a_quarter(plan, station) -> None:
    """Measured on the section from the checked poses themselves, not from the plan's spacing."""
    patch = section_patch(station, nominal_T_room_base(station))
    heads = [p.T_base_flange @ T_flange_head_of(None) for p in plan.poses]
    _, prints = footprints(patch, heads, head_field(), step_mm=2.0)
    assert plan.grid_shape == (5, 5)
    shares = [overlap(prints[a], prints[b]) for a, b in grid_neighbours(plan.row_counts)]
    assert len(shares) == 40 and min(shares) >= 0.25
    assert max(shares) < 0.5  # spread out, not piled up


def test_serpentine_order_moves_less_than_row_by_row(plan) -> None:
    settings = PlanSettings()
    joints = [p.joints_rad for p in plan.poses]
    serpentine = sum(move_s(a, b, settings) for a, b in zip(joints[:-1], joints[1:], strict=True))
    rows = [
        joints[j * 5 : (j + 1) * 5] if j % 2 == 0 else joints[j * 5 : (j + 1) * 5][::-1]
        for j in range(5)
    ]
    row_by_row = [q for row in rows for q in row]
    assert serpentine < sum(
        move_s(a, b, settings) for a, b in zip(row_by_row[:-1], row_by_row[1:], strict=True)
    )
    assert plan.duration_s == pytest.approx(
        25 * settings.measurement_s + serpentine + move_s(HOME, joints[0], settings)
    )


def test_window_follows_the_part_in_reach(station) -> None:
    """With the platform 1.6 m to the right, the left of the section is out of reach: the
    window moves right and every planned pose is still checked."""
    T_room_base = nominal_T_room_base(station).copy()
    T_room_base[:3, 3] += 1600.0 * station.wall.u_axis
    plan = plan_for(station, KINEMATICS, T_room_base=T_room_base, start_joints_rad=HOME)
    assert not plan.reach.all() and plan.reach[:, -1].any() and not plan.reach[:, 0].any()
    assert plan.assigned_mm[1] == pytest.approx(station.section.size_mm[0])
    assert len(plan.poses) + len(plan.refused) == 25


def test_out_of_reach_everywhere_is_refused(station) -> None:
    T_room_base = nominal_T_room_base(station).copy()
    T_room_base[:3, 3] -= 4000.0 * station.wall.normal  # 4 m back from the wall
    with pytest.raises(PoseRejected, match="no spot of the section is in reach"):
        plan_for(station, KINEMATICS, T_room_base=T_room_base)


def test_facing_pose_looks_along_the_normal() -> None:
    T = facing_pose(
        np.array([100.0, 200.0, 300.0]),
        np.array([0.0, -2.0, 0.0]),
        np.array([1.0, 0.5, 0.3]),
        distance_mm=500.0,
    )
    assert np.allclose(T[:3, 2], [0, 1, 0]) and np.allclose(T[:3, 3], [100, -300, 300])
    assert np.allclose(
        T[:3, 0], np.array([1.0, 0, 0.3]) / np.hypot(1.0, 0.3)
    )  # along, in the view plane
    assert np.isclose(np.linalg.det(T[:3, :3]), 1.0)


def test_footprint_of_a_head_square_to_a_plane() -> None:
    """The field's rectangle at the working distance, twice as large at twice the distance."""
    patch = SurfacePatch(
        np.zeros(3),
        np.array([1.0, 0, 0]),
        np.array([0, 0, 1.0]),
        np.array([0, -1.0, 0]),
        (1000.0, 800.0),
    )
    field = HeadField(300.0, 200.0, 500.0)
    uv, points = patch.grid(2.0)
    for distance, scale in ((500.0, 1.0), (1000.0, 2.0)):
        inside = footprint(
            points,
            facing_pose(patch.point(500, 400), patch.normal, patch.u_axis, distance_mm=distance),
            field,
        )
        assert inside.sum() * 4.0 == pytest.approx(300 * 200 * scale**2, rel=0.02)
        assert np.allclose(uv[inside].mean(axis=0), (500, 400), atol=1.0)


def test_footprints_near_the_aim_equal_the_whole_raster() -> None:
    """Testing only the cells near where a pose aims loses nothing, for tilts up to 35 deg."""
    from scipy.spatial.transform import Rotation

    patch = SurfacePatch(
        np.zeros(3),
        np.array([1.0, 0, 0]),
        np.array([0, 0, 1.0]),
        np.array([0, -1.0, 0]),
        (1200.0, 1000.0),
    )
    field = HeadField(294.0, 184.0, 500.0)
    poses = []
    for tilt_x, tilt_y, (u, v) in (
        (0, 0, (600, 500)),
        (35, 0, (300, 200)),
        (0, -35, (900, 800)),
        (25, 25, (400, 300)),
    ):
        T = facing_pose(patch.point(u, v), patch.normal, patch.u_axis, distance_mm=500.0)
        R = Rotation.from_euler("xy", [tilt_x, tilt_y], degrees=True).as_matrix()
        T[:3, :3] = T[:3, :3] @ R  # tilted about the head's own axes, through its origin
        poses.append(T)
    uv, prints = footprints(patch, poses, field, step_mm=4.0)
    _, points = patch.grid(4.0)
    for T, found in zip(poses, prints, strict=True):
        assert found.any() and np.array_equal(found, footprint(points, T, field))


def test_a_grid_one_row_short_of_the_budget_spends_it_in_the_middle_rows() -> None:
    assert row_counts((6, 4), 25) == (6, 7, 6, 6)
    assert row_counts((5, 5), 25) == (5,) * 5
    assert row_counts((2, 2), 25) == (2, 2)  # a small window keeps its small grid


def test_neighbours_of_uneven_rows_pair_each_pose_with_the_nearest_of_the_next_row() -> None:
    # rows of 2 and 3, serpentine: row 0 is poses 0, 1 (left to right), row 1 is 4, 3, 2
    pairs = {tuple(sorted(pair)) for pair in grid_neighbours((2, 3))}
    assert pairs == {(0, 1), (2, 3), (3, 4), (0, 4), (0, 3), (1, 2)}
    assert len(grid_neighbours((5,) * 5)) == 40


def test_a_station_sharing_its_section_still_takes_25_poses(station) -> None:
    """The lower half of the demo section (as the campaign shares it with the second lift
    height) fits a 6 x 4 grid; the 25th pose goes into a middle row."""
    plan = plan_for(station, KINEMATICS, start_joints_rad=HOME, share_mm=(0.0, 1200.0, 0.0, 523.0))
    assert len(plan.poses) == 25 and sorted(plan.row_counts) == [6, 6, 6, 7]
    assert plan.coverage > 0.99  # the window's top edge cuts the 2 mm raster's last row of cells
    assert plan.neighbour_overlap >= 0.25


def test_a_top_up_that_would_thin_the_overlap_keeps_the_regular_grid(station) -> None:
    """The ceiling's C1 share (rows 28 % apart) staggered would overlap its neighbours by
    only about 20 %: the plan keeps its 6 x 4 grid."""
    site = station.site
    wall, section = site.section("ceiling-rosette")
    ceiling = Station(
        site, wall, section, section.platform_positions[0], section.lift_heights_mm[0]
    )
    plan = plan_for(ceiling, KINEMATICS, share_mm=(0.0, 1200.0, 620.0, 1200.0))
    assert plan.row_counts == (6, 6, 6, 6) and plan.neighbour_overlap >= 0.25
