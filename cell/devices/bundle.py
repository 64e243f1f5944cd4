"""All devices of one cell, connected and put in their safe state together.

``with devices:`` connects them all and, however the block ends, leaves lights and projector
off, the arm and lift stopped and every device closed."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType

from cell.devices.arm import Arm
from cell.devices.lift import Lift
from cell.devices.platform import Platform
from headdriver.device import Device
from headdriver.interfaces import Camera, Lights, Projector
from planning.kinematics import ArmKinematics

logger = logging.getLogger("scancell.cell")


@dataclass
class CellDevices:
    """The cell's devices (real or virtual, the same interfaces) and the arm's nominal model."""

    arm: Arm
    lift: Lift
    platform: Platform
    projector: Projector
    cameras: tuple[Camera, Camera]
    lights: Lights
    kinematics: ArmKinematics

    def all(self) -> list[Device]:
        return [self.arm, self.lift, self.platform, self.projector, *self.cameras, self.lights]

    def connect(self, timeout_s: float = 10.0) -> None:
        """Connect every device; on any failure, close those already connected and re-raise."""
        done: list[Device] = []
        try:
            for device in self.all():
                device.connect(timeout_s=timeout_s)
                done.append(device)
        except BaseException:
            for device in reversed(done):
                _quietly(device.close)
            raise

    def make_safe(self) -> None:
        """Lights and projector off, arm and lift stopped. Never raises; logs what failed."""
        _quietly(self.lights.all_off)
        _quietly(self.projector.off)
        _quietly(self.arm.stop)
        _quietly(self.lift.stop)

    def close(self) -> None:
        self.make_safe()
        for device in reversed(self.all()):
            _quietly(device.close)

    def __enter__(self) -> CellDevices:
        self.connect()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()


def _quietly(action: Callable[[], object]) -> None:
    try:
        action()
    except Exception as exc:  # noqa: BLE001 - safe-state actions must all be tried
        logger.error("could not complete %s: %s", getattr(action, "__qualname__", action), exc)
