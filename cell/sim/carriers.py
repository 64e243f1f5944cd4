"""The virtual lift column and platform: each really stands a little off what it reports, by
seeded errors of a real lift's and a hand-placed platform's size.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cell.design import CellDesign
from cell.devices.lift import Lift, LiftLimitError
from cell.devices.platform import PlatformPosition
from cell.hardware.platform import OperatorPlatform
from cell.sim.faults import FaultPlan

LIFT_STOP_SIGMA_MM = 0.3
LIFT_SCALE_ERROR = 2e-4
LIFT_LEAN_DEG = 0.01
PLATFORM_SIGMA_MM = 15.0
PLATFORM_YAW_SIGMA_DEG = 0.4


class VirtualLift(Lift):
    """The lift column. The carriage stops within ``LIFT_STOP_SIGMA_MM`` (1 sigma) of the
    commanded height, with a ``LIFT_SCALE_ERROR`` scale error, and the column leans by about
    ``LIFT_LEAN_DEG``: the true ``T_platform_base`` is off by a fraction of a millimetre."""

    def __init__(self, design: CellDesign, *, seed: int, name: str = "lift") -> None:
        super().__init__(name)
        self._design = design
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x1F7]))
        self._lean = Rotation.from_rotvec(
            np.radians(LIFT_LEAN_DEG) * self._rng.standard_normal(3) * [1, 1, 0]
        )
        self._scale = 1.0 + LIFT_SCALE_ERROR * self._rng.standard_normal()
        self._reported = design.lift_travel_mm[0]
        self._true = self._reported
        self.faults = FaultPlan(name)

    @property
    def travel_mm(self) -> tuple[float, float]:
        return self._design.lift_travel_mm

    def _connect(self, timeout_s: float) -> None:
        pass

    def _close(self) -> None:
        pass

    def move_to(self, height_mm: float, *, timeout_s: float = 120.0) -> None:
        self._require_connected()
        self.faults.tick()
        low, high = self.travel_mm
        if not low <= height_mm <= high:
            raise LiftLimitError(
                self.name,
                f"height {height_mm:.0f} mm is outside the travel {low:.0f}-{high:.0f} mm",
                "Choose a lift height within the travel (site file lift_heights_mm).",
            )
        self._reported = float(height_mm)
        self._true = height_mm * self._scale + LIFT_STOP_SIGMA_MM * self._rng.standard_normal()

    def height_mm(self) -> float:
        self._require_connected()
        return self._reported

    def stop(self) -> None:
        pass

    def true_T_platform_base(self) -> np.ndarray:
        """Where the arm base really is on the platform (simulator scoring only)."""
        T = self._design.T_platform_base(self._true)
        T[:3, :3] = self._lean.as_matrix()
        return T


class VirtualPlatform(OperatorPlatform):
    """The platform. The position the operator enters (tape measure, floor marks) is off from
    where it really stands by ``PLATFORM_SIGMA_MM`` per axis and ``PLATFORM_YAW_SIGMA_DEG`` of
    yaw (1 sigma): centimetres, as docs/design.md ("The cell") says."""

    def __init__(self, *, seed: int, name: str = "platform") -> None:
        super().__init__(name)
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x91A7]))
        self._true = np.eye(4)

    def confirm_position(self, position: PlatformPosition) -> None:
        super().confirm_position(position)
        error = np.eye(4)
        error[:3, :3] = Rotation.from_euler(
            "z", np.radians(PLATFORM_YAW_SIGMA_DEG) * self._rng.standard_normal()
        ).as_matrix()
        error[:2, 3] = PLATFORM_SIGMA_MM * self._rng.standard_normal(2)
        self._true = position.T_room_platform @ error

    def true_T_room_platform(self) -> np.ndarray:
        """Where the platform really stands (simulator scoring only)."""
        return self._true.copy()
