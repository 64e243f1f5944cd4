"""The robot arm interface, in the project's units: ``T_base_flange`` (4, 4) mm (flange frame to
robot base frame), joints in radians. The arm moves only to checked poses.
"""

from __future__ import annotations

import abc
import enum

import numpy as np

from headdriver.device import Device, DeviceError
from planning.safety import CheckedPose


class ArmState(enum.Enum):
    IDLE = "idle"
    MOVING = "moving"
    PROTECTIVE_STOP = "protective_stop"
    EMERGENCY_STOP = "emergency_stop"
    STOPPED = "stopped"


class ProtectiveStopError(DeviceError):
    """The controller stopped the arm (contact, limit). The operator must clear it."""


class UnreachablePoseError(DeviceError):
    """The controller refused a target (no inverse kinematics or outside joint limits)."""


class Arm(Device):
    """A six-axis arm carrying the head on its flange. A real UR driver converts to ur-rtde's
    metres and rotation vectors at its edge (:mod:`cell.devices.ur_pose`).

    The interface is designed around ur-rtde's traps (docs/library-traps.md "Universal Robots
    and ur-rtde (1.6.5)"): a blocking move returns False, with no exception, on a protective
    stop; the constructors hold the GIL during a handshake without a timeout, and a dropped
    connection has crashed the process. The real driver therefore runs ur-rtde in a separate
    supervised process and turns every False, silence or crash into one of this module's
    errors."""

    @abc.abstractmethod
    def move_to(self, pose: CheckedPose, *, speed_fraction: float = 0.25) -> None:
        """Move in joint space to ``pose.joints_rad`` and block until it arrives. Only a
        :class:`planning.safety.CheckedPose` is taken: no pose reaches the arm unless reach,
        joint limits and wall clearance were checked.

        Raises :class:`ProtectiveStopError` if the arm stops on the way,
        :class:`UnreachablePoseError` if the controller refuses the target.
        """

    @abc.abstractmethod
    def reported_pose(self) -> np.ndarray:
        """``T_base_flange`` (4, 4) float64, mm, as the controller reports it."""

    @abc.abstractmethod
    def joint_positions(self) -> np.ndarray:
        """Joint angles (6,) float64, radians, as the encoders report them."""

    @abc.abstractmethod
    def state(self) -> ArmState: ...

    @abc.abstractmethod
    def stop(self) -> None:
        """Decelerate and hold. Always safe to call, also when not moving."""
