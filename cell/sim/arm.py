"""The virtual arm: a UR-like arm whose true kinematics differ from its nominal model.

:meth:`VirtualArm.reported_pose` is what a controller reports and what processing code may
read; :meth:`VirtualArm.true_T_base_flange` is truth, for scoring in tests and ``verify`` only.
"""

from __future__ import annotations

import functools
from dataclasses import replace
from typing import Literal, Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from cell.devices.arm import Arm, ArmState, ProtectiveStopError, UnreachablePoseError
from headdriver.device import DeviceTimeoutError
from planning.kinematics import ArmKinematics, DHParameters, forward, forward_many
from planning.safety import CheckedPose

LENGTH_ERROR_MM = 0.20
"""Error scale of the 12 DH link lengths and offsets (``a``, ``d``): machining and assembly
tolerances of tenths of a millimetre on 0.1-0.6 m castings; they dominate the error."""
ANGLE_ERROR_RAD = np.deg2rad(0.010)
"""Error scale of the joint zeros (``theta_offset``) and link twists (``alpha``): zeroing and
bearing-seat errors of this size give 0.1-0.2 mm each at 0.6-1.2 m lever arms."""
TARGET_MEDIAN_ERROR_MM = (0.45, 0.70)
"""Range of the seeded median position error over the workspace (:func:`perturbed_model`)."""
BASE_SHIFT_MM = 0.10
BASE_TILT_RAD = np.deg2rad(0.005)
"""Base mounting error scales, per axis: the DH base frame versus the real base."""
JOINT_NOISE_RAD = 1.2e-5
"""Repeatability: Gaussian joint noise (1 sigma, every joint) at the end of each move, set so
that the ISO 9283 position repeatability (mean distance to the barycentre + 3 sigma) is in the
class of UR's +-0.05 mm."""
MAX_JOINT_SPEED_RAD_S = np.deg2rad((120.0, 120.0, 180.0, 180.0, 180.0, 180.0))  # UR10e
SETTLE_S = 0.3
HOME_JOINTS_RAD = (0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0)
FaultKind = Literal["protective_stop", "no_answer"]


class Clock(Protocol):
    """A clock the simulation can advance (virtual) or wait on (wall clock)."""

    def sleep(self, seconds: float) -> None: ...

    def now(self) -> float: ...


def _signed_magnitudes(rng: np.random.Generator, scale: float, n: int) -> np.ndarray:
    """n errors: random sign times a magnitude uniform in [0.5, 1] * scale."""
    return rng.choice((-1.0, 1.0), size=n) * rng.uniform(0.5, 1.0, size=n) * scale


def _raw_errors(rng: np.random.Generator) -> np.ndarray:
    """Errors (30,): a (6) and d (6) mm, alpha (6) and theta (6) rad, base shift (3) mm and
    base tilt (3, rotation vector) rad."""
    scales = (LENGTH_ERROR_MM, LENGTH_ERROR_MM, ANGLE_ERROR_RAD, ANGLE_ERROR_RAD)
    parts = [_signed_magnitudes(rng, s, 6) for s in scales]
    parts += [_signed_magnitudes(rng, BASE_SHIFT_MM, 3), _signed_magnitudes(rng, BASE_TILT_RAD, 3)]
    return np.concatenate(parts)


def _apply_errors(nominal: DHParameters, errors: np.ndarray) -> tuple[DHParameters, np.ndarray]:
    """The true DH model and ``T_base_dhbase`` (4, 4) for errors (30,) (see _raw_errors)."""

    def shifted(values: tuple[float, ...], k: int) -> tuple[float, ...]:
        return tuple(float(v) for v in np.add(values, errors[6 * k : 6 * k + 6]))

    true_dh = replace(
        nominal,
        a_mm=shifted(nominal.a_mm, 0),
        d_mm=shifted(nominal.d_mm, 1),
        alpha_rad=shifted(nominal.alpha_rad, 2),
        theta_offset_rad=shifted(nominal.theta_offset_rad, 3),
    )
    T_base_dhbase = np.eye(4)
    T_base_dhbase[:3, 3] = errors[24:27]
    T_base_dhbase[:3, :3] = Rotation.from_rotvec(errors[27:30]).as_matrix()
    return true_dh, T_base_dhbase


@functools.cache
def _reference_joints() -> np.ndarray:
    """A fixed spread of joint sets (256, 6) over the workspace (upper arm above the shoulder)."""
    rng = np.random.default_rng(20240611)
    lows = (-np.pi, -np.pi, -0.9 * np.pi, -np.pi, -np.pi, -np.pi)
    highs = (np.pi, 0.0, 0.9 * np.pi, np.pi, np.pi, np.pi)
    q = rng.uniform(lows, highs, size=(256, 6))
    q.flags.writeable = False
    return q


def position_errors_mm(
    nominal: DHParameters, true_dh: DHParameters, T_base_dhbase: np.ndarray, joints_rad: np.ndarray
) -> np.ndarray:
    """|true - nominal| flange position (n,) mm at joint sets (n, 6) rad."""
    true_T = T_base_dhbase @ forward_many(true_dh, joints_rad)
    return np.linalg.norm(true_T[:, :3, 3] - forward_many(nominal, joints_rad)[:, :3, 3], axis=1)


def perturbed_model(
    nominal: DHParameters, *, rng: np.random.Generator
) -> tuple[DHParameters, np.ndarray]:
    """A true DH model near ``nominal`` and a base mounting error ``T_base_dhbase`` (4, 4).

    Each parameter error is a random sign times a magnitude uniform in [0.5, 1] x its scale
    (``LENGTH_ERROR_MM``, ``ANGLE_ERROR_RAD``, ``BASE_SHIFT_MM``, ``BASE_TILT_RAD``). The drawn
    errors are then scaled as a whole so that the median position error over a fixed spread
    of the workspace is a seeded value in ``TARGET_MEDIAN_ERROR_MM``: the seed changes the
    pattern of the error, not whether the arm is in UR's accuracy class (tenths of a
    millimetre to millimetres; tests/cell/sim/test_arm.py checks it).
    """
    errors = _raw_errors(rng)
    target_mm = rng.uniform(*TARGET_MEDIAN_ERROR_MM)
    median_mm = float(
        np.median(position_errors_mm(nominal, *_apply_errors(nominal, errors), _reference_joints()))
    )
    return _apply_errors(nominal, errors * (target_mm / median_mm))


class VirtualArm(Arm):
    """A simulated six-axis arm implementing :class:`cell.devices.arm.Arm`.

    The constructor does no I/O. ``kinematics`` is the nominal model (the one the controller
    and the planner use) with the joint limits the controller enforces. ``clock`` (with
    ``sleep(seconds)`` and ``now()``) is advanced by each move's duration; None: no waiting.
    """

    def __init__(
        self, name: str = "arm", *, kinematics: ArmKinematics, seed: int, clock: Clock | None = None
    ) -> None:
        super().__init__(name)
        self.kinematics = kinematics
        self._clock = clock
        model_seq, noise_seq = np.random.SeedSequence(seed).spawn(2)
        self._true_dh, self._T_base_dhbase = perturbed_model(
            kinematics.dh, rng=np.random.default_rng(model_seq)
        )
        self._noise = np.random.default_rng(noise_seq)
        self._joints = np.array(HOME_JOINTS_RAD, dtype=float)
        self._state = ArmState.IDLE
        self._moves_started = 0
        self._faults: dict[int, FaultKind] = {}

    # -- Device --------------------------------------------------------------------------
    def _connect(self, timeout_s: float) -> None:
        if self._state is not ArmState.PROTECTIVE_STOP:
            self._state = ArmState.IDLE

    def _close(self) -> None:
        self.stop()

    # -- Arm -----------------------------------------------------------------------------
    def move_to(self, pose: CheckedPose, *, speed_fraction: float = 0.25) -> None:
        """Move to ``pose.joints_rad`` (plus repeatability noise); see :class:`Arm`."""
        self._require_connected()
        if not 0.0 < speed_fraction <= 1.0:
            raise ValueError(f"{self.name}: speed_fraction must be in (0, 1], got {speed_fraction}")
        self._refuse_if_stopped()
        target = np.array(pose.joints_rad, dtype=float)
        self._refuse_outside_limits(target)
        self._moves_started += 1
        fault = self._faults.pop(self._moves_started, None)
        self._travel(target, speed_fraction=speed_fraction, fault=fault)

    def reported_pose(self) -> np.ndarray:
        """``T_base_flange`` (4, 4) float64 mm: nominal kinematics of the encoder joints."""
        self._require_connected()
        return self.kinematics.forward(self._joints)

    def joint_positions(self) -> np.ndarray:
        """Encoder joints (6,) float64 rad."""
        self._require_connected()
        return self._joints.copy()

    def state(self) -> ArmState:
        self._require_connected()
        return self._state

    def stop(self) -> None:
        """Hold where the arm is. Safe at any time, connected or not; keeps a protective stop."""
        if self._state is not ArmState.PROTECTIVE_STOP:
            self._state = ArmState.STOPPED

    # -- simulation only -----------------------------------------------------------------
    def true_T_base_flange(self) -> np.ndarray:
        """Truth: where the flange really is, (4, 4) float64 mm. For scoring only."""
        return self._T_base_dhbase @ forward(self._true_dh, self._joints)

    @property
    def moves_started(self) -> int:
        """How many moves the arm has started (refused targets do not count)."""
        return self._moves_started

    def inject_fault(self, kind: FaultKind, *, on_move: int) -> None:
        """Make move number ``on_move`` (1-based, counting from construction) fail with ``kind``.

        "protective_stop": the arm stops halfway and raises ProtectiveStopError; it stays in
        PROTECTIVE_STOP until :meth:`clear_protective_stop`. "no_answer": the arm completes
        the move but the link drops: DeviceTimeoutError, and the arm must be reconnected.
        """
        if kind not in ("protective_stop", "no_answer"):
            raise ValueError(f"{self.name}: unknown fault {kind!r}")
        if on_move <= self._moves_started:
            raise ValueError(
                f"{self.name}: move {on_move} has already started "
                f"({self._moves_started} moves so far)"
            )
        self._faults[on_move] = kind

    def clear_protective_stop(self) -> None:
        """What the operator does on the pendant after making the cell safe."""
        self._require_connected()
        if self._state is ArmState.PROTECTIVE_STOP:
            self._state = ArmState.IDLE

    # -- internals -----------------------------------------------------------------------
    def _refuse_if_stopped(self) -> None:
        if self._state is ArmState.PROTECTIVE_STOP:
            raise ProtectiveStopError(
                self.name,
                "the arm is in a protective stop",
                "Check the cell, then clear the stop on the pendant.",
            )

    def _refuse_outside_limits(self, target: np.ndarray) -> None:
        if not self.kinematics.limits.contains(target):
            raise UnreachablePoseError(
                self.name,
                f"target joints {np.round(target, 4).tolist()} rad are outside the "
                "controller's joint limits",
                "Re-plan the pose with the controller's joint limits in check_pose.",
            )

    def _travel(
        self, target: np.ndarray, *, speed_fraction: float, fault: FaultKind | None
    ) -> None:
        self._state = ArmState.MOVING
        if fault == "protective_stop":
            self._stop_halfway(target, speed_fraction=speed_fraction)
        self._arrive(target, speed_fraction=speed_fraction)
        self._state = ArmState.IDLE
        if fault == "no_answer":
            self._drop_link()

    def _stop_halfway(self, target: np.ndarray, *, speed_fraction: float) -> None:
        self._arrive(0.5 * (self._joints + target), speed_fraction=speed_fraction)
        self._state = ArmState.PROTECTIVE_STOP
        raise ProtectiveStopError(
            self.name,
            "protective stop during the move (contact?)",
            "Check the head and the wall for contact, clear the stop on "
            "the pendant, then re-run from this pose.",
        )

    def _drop_link(self) -> None:
        self._connected = False
        raise DeviceTimeoutError(
            self.name,
            "no answer from the controller after a move",
            "Check the network cable and the controller, reconnect, and "
            "read joint_positions() before moving again.",
        )

    def _arrive(self, joints: np.ndarray, *, speed_fraction: float) -> None:
        duration = self._duration_s(joints, speed_fraction=speed_fraction)
        self._joints = joints + self._noise.normal(0.0, JOINT_NOISE_RAD, size=6)
        if self._clock is not None and duration > 0:
            self._clock.sleep(duration)

    def _duration_s(self, target: np.ndarray, *, speed_fraction: float) -> float:
        """Move time (s): the slowest joint at ``speed_fraction`` of its top speed, + settling."""
        travel = np.max(np.abs(target - self._joints) / MAX_JOINT_SPEED_RAD_S)
        return float(travel / speed_fraction + SETTLE_S) if travel > 0 else 0.0
