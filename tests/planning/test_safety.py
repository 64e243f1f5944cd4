"""Pose checks: reach, joint limits, wall clearance, and the CheckedPose guarantee."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics, JointLimits
from planning.safety import (
    CheckedPose,
    HeadEnvelope,
    PoseRejected,
    WallPlane,
    _elbow_up,
    _wrist_away,
    check_pose,
    preferred_solution,
)

KIN = ArmKinematics(UR10E_DH, UR10E_LIMITS)
ENVELOPE = HeadEnvelope.box(length_mm=260.0, width_mm=520.0, height_mm=200.0, behind_mm=150.0)
# Wall 1100 mm in front of the base along +x, facing the arm; carvings stand out 20 mm.
WALL = WallPlane(
    "north",
    point_mm=np.array([1100.0, 0.0, 0.0]),
    normal=np.array([-2.0, 0, 0]),
    relief_envelope_mm=20.0,
)
FACING_X = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # tool axis +x
FACING_DOWN = np.diag([1.0, -1.0, -1.0])


def pose(position_mm: tuple[float, float, float], R: np.ndarray = FACING_X) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = position_mm
    return T


def check(T: np.ndarray, **overrides: object) -> CheckedPose:
    options = dict(kinematics=KIN, walls=[WALL], envelope=ENVELOPE, clearance_mm=100.0)
    options.update(overrides)
    return check_pose(T, **options)


def test_good_pose_passes_with_hand_computed_clearance() -> None:
    checked = check(pose((600.0, 0.0, 400.0)))
    # head front at 600 + 260 = 860 mm; relief starts at 1100 - 20 = 1080 mm
    assert checked.min_clearance_mm == pytest.approx(220.0)
    assert checked.nearest_wall == "north"
    np.testing.assert_allclose(KIN.forward(checked.joints_rad), checked.T_base_flange, atol=1e-6)
    assert UR10E_LIMITS.contains(checked.joints_rad)


def test_wall_normal_is_normalised() -> None:
    np.testing.assert_allclose(WALL.normal, [-1.0, 0.0, 0.0])
    assert WALL.distance_mm(np.array([[1000.0, 5.0, 9.0]]))[0] == pytest.approx(100.0)


def test_pose_too_close_to_the_wall_is_rejected() -> None:
    with pytest.raises(PoseRejected) as info:
        check(pose((800.0, 0.0, 400.0)))  # head front at 1060 mm: 20 mm from the relief
    assert info.value.reason == "clearance"
    message = str(info.value)
    assert "(800.0, 0.0, 400.0)" in message and "'north'" in message and "pull" in message


def test_relief_envelope_counts() -> None:
    flat = dataclasses.replace(WALL, relief_envelope_mm=0.0)
    deep = dataclasses.replace(WALL, relief_envelope_mm=150.0)
    T = pose((700.0, 0.0, 400.0))  # head front at 960 mm
    assert check(T, walls=[flat]).min_clearance_mm == pytest.approx(140.0)
    with pytest.raises(PoseRejected, match="clearance|relief"):
        check(T, walls=[deep])


def test_arm_links_are_checked_not_only_the_head() -> None:
    ceiling = WallPlane(
        "ceiling", point_mm=np.array([0.0, 0.0, 600.0]), normal=np.array([0.0, 0.0, -1.0])
    )
    T = pose((700.0, 0.0, 300.0), FACING_DOWN)
    assert ENVELOPE.points_base_mm(T)[:, 2].max() == pytest.approx(450.0)  # head is clear
    with pytest.raises(PoseRejected) as info:
        check(T, walls=[WALL, ceiling], clearance_mm=50.0)  # but the elbow is up at ~710 mm
    assert info.value.reason == "clearance" and "'ceiling'" in str(info.value)


def test_out_of_reach() -> None:
    with pytest.raises(PoseRejected) as info:
        check(pose((1600.0, 0.0, 400.0)), walls=[dataclasses.replace(WALL, point_mm=(3000, 0, 0))])
    assert info.value.reason == "out_of_reach"
    assert "reach" in str(info.value) and "platform" in str(info.value)


def test_joint_limits() -> None:
    narrow = JointLimits(
        lower_rad=(-0.1,) + UR10E_LIMITS.lower_rad[1:],
        upper_rad=(0.1,) + UR10E_LIMITS.upper_rad[1:],
    )
    kin = ArmKinematics(UR10E_DH, narrow)
    side = pose((0.0, 800.0, 400.0), np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0, 0]]))
    assert len(KIN.inverse(side)) > 0  # reachable with the full ranges
    with pytest.raises(PoseRejected) as info:
        check(side, kinematics=kin)
    assert info.value.reason == "joint_limits"


def test_default_choice_is_elbow_up() -> None:
    checked = check(pose((600.0, 0.0, 400.0)))
    shoulder, elbow, wrist = KIN.link_origins(checked.joints_rad)[1:4]
    assert elbow[2] > max(shoulder[2], wrist[2])


def test_reference_joints_pick_the_nearest_solution() -> None:
    T = pose((600.0, 200.0, 500.0))
    candidates = KIN.principal_inverse(T)
    for reference in candidates:
        checked = check(
            T,
            reference_joints_rad=reference + 0.01,
            walls=[dataclasses.replace(WALL, point_mm=(5000, 0, 0))],
        )
        np.testing.assert_allclose(checked.joints_rad, reference, atol=1e-9)


def test_checked_pose_cannot_be_made_directly() -> None:
    with pytest.raises(TypeError, match="check_pose"):
        CheckedPose(np.eye(4), np.zeros(6), 100.0, "north")
    checked = check(pose((600.0, 0.0, 400.0)))
    with pytest.raises(TypeError):
        dataclasses.replace(checked, min_clearance_mm=1e6)


def test_checked_pose_is_immutable_and_does_not_share_the_input() -> None:
    T = pose((600.0, 0.0, 400.0))
    checked = check(T)
    T[0, 3] = 900.0
    assert checked.T_base_flange[0, 3] == 600.0
    with pytest.raises(ValueError):
        checked.joints_rad[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        checked.min_clearance_mm = 1e6  # type: ignore[misc]


def test_box_envelope_has_eight_corners() -> None:
    corners = HeadEnvelope.box(length_mm=300.0, width_mm=400.0, height_mm=100.0, behind_mm=50.0)
    pts = corners.points_flange_mm
    assert pts.shape == (8, 3)
    np.testing.assert_allclose(pts.min(axis=0), [-200.0, -50.0, -50.0])
    np.testing.assert_allclose(pts.max(axis=0), [200.0, 50.0, 300.0])


def test_no_walls_is_an_error() -> None:
    with pytest.raises(ValueError, match="walls"):
        check(pose((600.0, 0.0, 400.0)), walls=[])


def test_default_choice_ranks_every_wrapped_solution() -> None:
    """The preferred solution equals ranking each of the (up to hundreds of) wrapped
    solutions by elbow up, wrist away, then the smallest joint angles, on random poses."""
    kinematics = ArmKinematics(UR10E_DH, UR10E_LIMITS)

    def brute_force(solutions: np.ndarray) -> np.ndarray:
        def rank(q: np.ndarray) -> tuple[bool, bool, float]:
            origins = kinematics.link_origins(q)
            return (not _elbow_up(origins), not _wrist_away(origins), float(np.sum(q**2)))

        return min(solutions, key=rank)

    rng = np.random.default_rng(11)
    for _ in range(40):
        solutions = kinematics.inverse(kinematics.forward(rng.uniform(-3.0, 3.0, 6)))
        chosen = preferred_solution(solutions, kinematics=kinematics, reference_joints_rad=None)
        assert np.array_equal(chosen, brute_force(solutions))
