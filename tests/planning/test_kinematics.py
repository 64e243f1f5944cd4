"""Forward and inverse kinematics of the UR10e against hand-derived poses and round trips."""

from __future__ import annotations

import numpy as np
import pytest

from planning.kinematics import (
    UR10E_DH,
    UR10E_LIMITS,
    ArmKinematics,
    DHParameters,
    JointLimits,
    forward,
    forward_many,
)

D1, A2, A3, D4, D5, D6 = 180.7, -612.7, -571.55, 174.15, 119.85, 116.55


@pytest.fixture
def ur10e() -> ArmKinematics:
    return ArmKinematics(UR10E_DH, UR10E_LIMITS)


def _random_joints(rng: np.random.Generator, n: int) -> np.ndarray:
    """Joint sets (n, 6) uniform inside the UR10e limits."""
    return rng.uniform(UR10E_LIMITS.lower_rad, UR10E_LIMITS.upper_rad, size=(n, 6))


def _rotation_angles(R1: np.ndarray, R2: np.ndarray) -> np.ndarray:
    """Angles (n,) rad of R1[i]^T R2 for R1 (n, 3, 3); accurate near zero (skew part)."""
    D = np.swapaxes(R1, 1, 2) @ R2
    skew = np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0], D[:, 1, 0] - D[:, 0, 1]])
    cos = (np.trace(D, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arctan2(np.linalg.norm(skew, axis=0) / 2.0, cos)


def test_zero_pose_follows_from_dh(ur10e: ArmKinematics) -> None:
    # All joints zero: the arm lies along -x; d4 and d6 both point along -y, d5 along -z.
    T = ur10e.forward(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [A2 + A3, -(D4 + D6), D1 - D5], atol=1e-9)
    np.testing.assert_allclose(T[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_straight_up_pose(ur10e: ArmKinematics) -> None:
    # (0, -90, 0, -90, 0, 0) deg: upper arm and forearm vertical, wrist 2 on top.
    T = ur10e.forward(np.array([0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]))
    np.testing.assert_allclose(T[:3, 3], [0.0, -(D4 + D6), D1 - A2 - A3 + D5], atol=1e-9)


def test_base_rotation_turns_the_flange_about_z(ur10e: ArmKinematics) -> None:
    T = ur10e.forward(np.array([np.pi / 2, 0, 0, 0, 0, 0]))
    np.testing.assert_allclose(T[:3, 3], [D4 + D6, A2 + A3, D1 - D5], atol=1e-9)


def test_link_origins_start_at_base_and_end_at_flange(ur10e: ArmKinematics) -> None:
    q = np.array([0.3, -1.2, 1.1, -0.5, 0.7, 0.2])
    origins = ur10e.link_origins(q)
    assert origins.shape == (7, 3)
    np.testing.assert_allclose(origins[0], 0.0)
    np.testing.assert_allclose(origins[1], [0, 0, D1], atol=1e-9)
    np.testing.assert_allclose(origins[6], ur10e.forward(q)[:3, 3])
    # upper arm and forearm lengths are |a2| and |a3|
    assert np.linalg.norm(origins[2] - origins[1]) == pytest.approx(abs(A2))
    assert np.linalg.norm(origins[3] - origins[2]) == pytest.approx(abs(A3))


def test_inverse_round_trip_on_random_poses(ur10e: ArmKinematics) -> None:
    rng = np.random.default_rng(7)
    for q in _random_joints(rng, 250):
        T = ur10e.forward(q)
        solutions = ur10e.inverse(T)
        assert len(solutions) > 0
        assert np.all(solutions >= UR10E_LIMITS.lower_rad)
        assert np.all(solutions <= UR10E_LIMITS.upper_rad)
        reached = forward_many(UR10E_DH, solutions)
        assert np.max(np.linalg.norm(reached[:, :3, 3] - T[:3, 3], axis=1)) < 1e-6
        assert np.max(_rotation_angles(reached[:, :3, :3], T[:3, :3])) < 1e-9
        # the joints we started from are among the solutions
        assert np.min(np.max(np.abs(solutions - q), axis=1)) < 1e-7


def test_inverse_returns_up_to_eight_principal_solutions(ur10e: ArmKinematics) -> None:
    q = np.array([0.4, -1.3, 1.5, -1.2, -1.4, 0.3])  # a generic reaching pose
    principal = ur10e.principal_inverse(ur10e.forward(q))
    assert len(principal) == 8
    assert np.all(np.abs(principal) <= np.pi + 1e-12)
    assert len(np.unique(np.round(principal, 6), axis=0)) == 8


def test_solutions_respect_joint_limits() -> None:
    limits = JointLimits(
        lower_rad=(-np.pi, -np.pi, -np.pi, -np.pi, -np.pi, 0.0),
        upper_rad=(np.pi, 0.0, np.pi, np.pi, np.pi, np.pi),
    )
    kin = ArmKinematics(UR10E_DH, limits)
    full = ArmKinematics(UR10E_DH, UR10E_LIMITS)
    rng = np.random.default_rng(11)
    for q in _random_joints(rng, 50):
        T = kin.forward(q)
        solutions = kin.inverse(T)
        assert all(limits.contains(s) for s in solutions)
        assert len(solutions) < len(full.inverse(T))


def test_wraps_expand_within_limits(ur10e: ArmKinematics) -> None:
    q = np.array([0.4, -1.3, 1.5, -1.2, -1.4, 0.3])
    solutions = ur10e.inverse(ur10e.forward(q))
    # joints 1, 2, 4, 5, 6 may each be taken +-2 pi; the elbow (+-pi) may not
    assert np.any(np.abs(solutions[:, 0] - (q[0] - 2 * np.pi)) < 1e-9)
    assert np.all(np.abs(solutions[:, 2]) <= np.pi + 1e-12)
    assert len(solutions) == 8 * 2**5


def test_unreachable_poses_have_no_solution(ur10e: ArmKinematics) -> None:
    far = np.eye(4)
    far[:3, 3] = (1800.0, 0.0, 400.0)  # beyond the 1300 mm reach
    assert ur10e.inverse(far).shape == (0, 6)
    assert ur10e.nearest_inverse(far, reference_joints_rad=np.zeros(6)) is None
    on_axis = np.eye(4)
    on_axis[:3, 3] = (0.0, 0.0, 900.0 + D6)  # wrist centre on the base axis, closer than d4
    assert len(ur10e.inverse(on_axis)) == 0


def test_nearest_inverse_picks_the_reference_branch(ur10e: ArmKinematics) -> None:
    q = np.array([0.4, -1.3, 1.5, -1.2, -1.4, 0.3])
    T = ur10e.forward(q)
    found = ur10e.nearest_inverse(T, reference_joints_rad=q + 0.05)
    np.testing.assert_allclose(found, q, atol=1e-9)
    other = ur10e.nearest_inverse(T, reference_joints_rad=q + np.array([0, 0, -3.0, 0, 0, 0]))
    assert other is not None and other[2] < 0  # the elbow-flipped branch


def test_theta_offsets_are_honoured() -> None:
    offsets = (0.01, -0.02, 0.015, 0.0, 0.03, -0.01)
    dh = DHParameters(UR10E_DH.a_mm, UR10E_DH.d_mm, UR10E_DH.alpha_rad, offsets)
    kin = ArmKinematics(dh, UR10E_LIMITS)
    q = np.array([0.2, -1.0, 1.2, -0.8, 1.1, 0.4])
    np.testing.assert_allclose(kin.forward(q), forward(UR10E_DH, q + np.array(offsets)))
    assert np.min(np.max(np.abs(kin.inverse(kin.forward(q)) - q), axis=1)) < 1e-9


def test_generic_forward_and_non_ur_geometry() -> None:
    a = list(UR10E_DH.a_mm)
    a[0] = 0.4  # a perturbed model: forward works, the closed form does not apply
    dh = DHParameters(tuple(a), UR10E_DH.d_mm, UR10E_DH.alpha_rad)
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert forward(dh, q)[0, 3] == pytest.approx(A2 + A3 + 0.4)
    with pytest.raises(ValueError, match="nominal geometry"):
        ArmKinematics(dh, UR10E_LIMITS).inverse(forward(dh, q))


def test_forward_many_matches_forward_and_inputs_untouched() -> None:
    q = _random_joints(np.random.default_rng(3), 20)
    q.flags.writeable = False  # a numeric function must not write to its input
    many = forward_many(UR10E_DH, q)
    np.testing.assert_allclose(many, np.array([forward(UR10E_DH, x) for x in q]), atol=1e-9)
    ArmKinematics(UR10E_DH, UR10E_LIMITS).inverse(many[0])


def test_dh_parameters_validate_length() -> None:
    with pytest.raises(ValueError, match="6 finite"):
        DHParameters((0.0,) * 5, UR10E_DH.d_mm, UR10E_DH.alpha_rad)
