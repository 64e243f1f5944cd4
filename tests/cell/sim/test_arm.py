"""The virtual arm: accuracy class, repeatability, determinism, errors and faults."""

from __future__ import annotations

import numpy as np
import pytest

from cell.devices.arm import ArmState, ProtectiveStopError, UnreachablePoseError
from cell.sim.arm import VirtualArm
from headdriver.device import DeviceNotConnectedError, DeviceTimeoutError
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics, JointLimits
from planning.safety import CheckedPose, HeadEnvelope, WallPlane, check_pose

KIN = ArmKinematics(UR10E_DH, UR10E_LIMITS)
FAR_FLOOR = WallPlane("floor", point_mm=np.array([0.0, 0.0, -5000.0]), normal=np.array([0, 0, 1.0]))
ENVELOPE = HeadEnvelope.box()
REACHING_JOINTS = np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.0])  # flange ~1 m out


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def sleep(self, seconds: float) -> None:
        self.t += seconds

    def now(self) -> float:
        return self.t


def checked(joints: np.ndarray, kinematics: ArmKinematics = KIN) -> CheckedPose:
    """A CheckedPose for exactly these joints (they are the nearest solution to themselves)."""
    return check_pose(
        kinematics.forward(joints),
        kinematics=kinematics,
        walls=[FAR_FLOOR],
        envelope=ENVELOPE,
        clearance_mm=0.0,
        reference_joints_rad=joints,
    )


def connected_arm(seed: int = 1, **kwargs: object) -> VirtualArm:
    arm = VirtualArm(kinematics=KIN, seed=seed, **kwargs)
    arm.connect(timeout_s=1.0)
    return arm


@pytest.fixture(scope="module")
def workspace_poses() -> list[CheckedPose]:
    """300 poses spread over the workspace (upper arm above the shoulder, any wrist)."""
    rng = np.random.default_rng(99)
    lows = (-np.pi, -np.pi, -0.9 * np.pi, -np.pi, -np.pi, -np.pi)
    highs = (np.pi, 0.0, 0.9 * np.pi, np.pi, np.pi, np.pi)
    return [checked(q) for q in rng.uniform(lows, highs, size=(300, 6))]


def _position_errors_mm(arm: VirtualArm, poses: list[CheckedPose]) -> np.ndarray:
    errors = []
    for pose in poses:
        arm.move_to(pose)
        offset = arm.reported_pose()[:3, 3] - arm.true_T_base_flange()[:3, 3]
        errors.append(np.linalg.norm(offset))
    return np.array(errors)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reported_pose_is_off_like_a_real_arm(
    seed: int, workspace_poses: list[CheckedPose]
) -> None:
    errors = _position_errors_mm(connected_arm(seed), workspace_poses)
    assert 0.3 <= np.median(errors) <= 1.0
    assert np.percentile(errors, 95) <= 1.5
    assert errors.min() < 0.3 < errors.max()  # the error varies over the workspace


def test_reported_pose_is_nominal_kinematics_of_the_encoders() -> None:
    arm = connected_arm()
    target = checked(REACHING_JOINTS)
    arm.move_to(target)
    joints = arm.joint_positions()
    assert 0 < np.max(np.abs(joints - REACHING_JOINTS)) < 1e-4  # repeatability noise only
    np.testing.assert_allclose(arm.reported_pose(), KIN.forward(joints), atol=1e-12)
    assert not np.allclose(arm.true_T_base_flange(), arm.reported_pose(), atol=1e-3)


def test_repeatability_is_ur_class() -> None:
    arm = connected_arm(seed=4)
    target, elsewhere = checked(REACHING_JOINTS), checked(REACHING_JOINTS + 0.2)
    positions = []
    for _ in range(30):
        arm.move_to(elsewhere)
        arm.move_to(target)
        positions.append(arm.true_T_base_flange()[:3, 3])
    distances = np.linalg.norm(np.array(positions) - np.mean(positions, axis=0), axis=1)
    rp_mm = distances.mean() + 3.0 * distances.std(ddof=1)  # ISO 9283 repeatability
    assert 0.01 < rp_mm <= 0.06


def test_same_seed_same_arm_different_seed_different_model() -> None:
    poses = [checked(REACHING_JOINTS), checked(REACHING_JOINTS - 0.3)]
    runs = []
    for seed in (3, 3, 4):
        arm = connected_arm(seed)
        for pose in poses:
            arm.move_to(pose)
        runs.append((arm.joint_positions(), arm.true_T_base_flange()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    a, b = VirtualArm(kinematics=KIN, seed=3), VirtualArm(kinematics=KIN, seed=4)
    assert np.linalg.norm(a.true_T_base_flange()[:3, 3] - b.true_T_base_flange()[:3, 3]) > 0.05


def test_commands_before_connect_are_refused() -> None:
    arm = VirtualArm(kinematics=KIN, seed=0)
    for command in (
        lambda: arm.move_to(checked(REACHING_JOINTS)),
        arm.reported_pose,
        arm.joint_positions,
        arm.state,
    ):
        with pytest.raises(DeviceNotConnectedError, match="connect"):
            command()
    arm.stop()  # always safe


def test_controller_refuses_joints_outside_its_limits() -> None:
    narrow = JointLimits(lower_rad=(-1.0,) * 6, upper_rad=(1.0,) * 6)
    arm = VirtualArm(kinematics=ArmKinematics(UR10E_DH, narrow), seed=0)
    arm.connect(timeout_s=1.0)
    before = arm.joint_positions()
    with pytest.raises(UnreachablePoseError, match="joint limits"):
        arm.move_to(checked(REACHING_JOINTS + np.array([0, 0, 0, 0, -1.0, 0])))  # planned wide
    np.testing.assert_array_equal(arm.joint_positions(), before)
    assert arm.moves_started == 0


def test_protective_stop_fault() -> None:
    arm = connected_arm()
    arm.inject_fault("protective_stop", on_move=2)
    home = arm.joint_positions()
    arm.move_to(checked(REACHING_JOINTS))
    with pytest.raises(ProtectiveStopError, match="pendant"):
        arm.move_to(checked(REACHING_JOINTS + 0.4))
    assert arm.state() is ArmState.PROTECTIVE_STOP
    assert np.max(np.abs(arm.joint_positions() - (REACHING_JOINTS + 0.2))) < 1e-3  # halfway
    with pytest.raises(ProtectiveStopError):
        arm.move_to(checked(REACHING_JOINTS))  # stays stopped until cleared
    arm.clear_protective_stop()
    arm.move_to(checked(home))
    assert arm.state() is ArmState.IDLE


def test_no_answer_fault_drops_the_link() -> None:
    arm = connected_arm()
    arm.inject_fault("no_answer", on_move=1)
    with pytest.raises(DeviceTimeoutError, match="reconnect"):
        arm.move_to(checked(REACHING_JOINTS))
    assert not arm.connected
    with pytest.raises(DeviceNotConnectedError):
        arm.state()
    arm.connect(timeout_s=1.0)
    assert arm.state() is ArmState.IDLE
    assert np.max(np.abs(arm.joint_positions() - REACHING_JOINTS)) < 1e-4  # it did arrive


def test_fault_on_a_past_move_is_an_error() -> None:
    arm = connected_arm()
    arm.move_to(checked(REACHING_JOINTS))
    with pytest.raises(ValueError, match="already"):
        arm.inject_fault("protective_stop", on_move=1)
    with pytest.raises(ValueError, match="unknown"):
        arm.inject_fault("meteor", on_move=5)  # type: ignore[arg-type]


def test_moves_advance_the_virtual_clock() -> None:
    clock = FakeClock()
    arm = connected_arm(clock=clock)
    start = arm.joint_positions()
    arm.move_to(checked(start + np.array([np.pi / 2, 0, 0, 0, 0, 0])), speed_fraction=0.5)
    # base joint at 120 deg/s x 0.5: 90 deg take 1.5 s, plus 0.3 s settling
    assert clock.now() == pytest.approx(1.8, abs=0.01)
    with pytest.raises(ValueError, match="speed_fraction"):
        arm.move_to(checked(start), speed_fraction=1.5)


def test_stop_is_always_safe() -> None:
    arm = connected_arm()
    arm.stop()
    arm.stop()
    assert arm.state() is ArmState.STOPPED
    arm.move_to(checked(REACHING_JOINTS))  # a new move after a stop is allowed
    assert arm.state() is ArmState.IDLE
    arm.close()
    arm.stop()
