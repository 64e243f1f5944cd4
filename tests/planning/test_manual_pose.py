"""Manual poses from a clicked point and normal: the head aims at the spot from the working
distance, tilted if asked, and a pose that cannot be done is refused with its reason."""

from __future__ import annotations

import numpy as np
import pytest

from cell.pose.positioning import Station
from cell.pose.stations import head_field, nominal_T_room_base, section_patch, station_context
from planning.footprint import aim
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics, JointLimits
from planning.manual_pose import manual_pose
from planning.safety import PoseRejected

KINEMATICS = ArmKinematics(UR10E_DH, UR10E_LIMITS)


@pytest.fixture(scope="module")
def setting(demo_site):  # type: ignore[no-untyped-def]
    station = Station.first_of(demo_site, "north-panel-A")
    T_room_base = nominal_T_room_base(station)
    return section_patch(station, T_room_base), station_context(
        station, T_room_base, KINEMATICS, None
    )


def _head(pose, context) -> np.ndarray:  # type: ignore[no-untyped-def]
    return pose.T_base_flange @ context.T_flange_head


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (20.0, 0.0), (-10.0, 15.0)])
def test_the_head_aims_at_the_clicked_spot(setting, tilt) -> None:
    patch, context = setting
    pose = manual_pose(
        patch.point(300.0, 650.0),
        patch.normal,
        context,
        head_field(),
        tilt_deg=tilt,
        along=patch.u_axis,
    )
    T = _head(pose, context)
    assert np.allclose(aim(patch, T), (300.0, 650.0), atol=1e-6)
    assert np.linalg.norm(T[:3, 3] - patch.point(300.0, 650.0)) == pytest.approx(500.0)
    angle = np.degrees(np.arccos(-T[:3, 2] @ patch.normal))
    assert angle == pytest.approx(
        np.degrees(np.arccos(np.cos(np.radians(tilt[0])) * np.cos(np.radians(tilt[1])))), abs=1e-6
    )


def test_a_spot_out_of_reach_is_refused(setting) -> None:
    patch, context = setting
    with pytest.raises(PoseRejected) as refusal:
        manual_pose(
            patch.point(3000.0, 500.0), patch.normal, context, head_field()
        )  # 2.4 m along the wall
    assert refusal.value.reason == "out_of_reach" and "out of the arm's reach" in str(refusal.value)


def test_a_steep_tilt_that_brings_the_head_too_close_is_refused(setting) -> None:
    patch, context = setting
    with pytest.raises(PoseRejected) as refusal:
        manual_pose(
            patch.point(600.0, 500.0),
            patch.normal,
            context,
            head_field(),
            tilt_deg=(0.0, 75.0),
            along=patch.u_axis,
        )
    assert refusal.value.reason == "clearance" and "tilt 0, 75 deg" in str(refusal.value)


def test_a_pose_outside_the_joint_limits_is_refused(setting) -> None:
    patch, context = setting
    tight = ArmKinematics(UR10E_DH, JointLimits((-0.1,) * 6, (0.1,) * 6))
    narrow = type(context)(
        tight, context.walls, context.envelope, context.clearance_mm, context.T_flange_head
    )
    with pytest.raises(PoseRejected) as refusal:
        manual_pose(patch.point(600.0, 500.0), patch.normal, narrow, head_field())
    assert refusal.value.reason == "joint_limits"


def test_bad_clicks_are_errors(setting) -> None:
    patch, context = setting
    with pytest.raises(ValueError, match="non-zero normal"):
        manual_pose(patch.point(600.0, 500.0), np.zeros(3), context, head_field())
