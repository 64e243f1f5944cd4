"""The lift column's driver over its serial line protocol (docs/serial-protocols.md, "Lift"):
a move is one command, then its state is polled until it reports arrival; a move that never
arrives is stopped at its timeout."""

from __future__ import annotations

import time

from cell.devices.lift import Lift, LiftLimitError
from cell.hardware.file import SerialDevice
from cell.hardware.serial_driver import SerialDriver
from headdriver.device import DeviceError, DeviceTimeoutError

MODEL = "SCANCELL-LIFT"
POLL_S = 0.05
ARRIVED_WITHIN_MM = 1.0
"""A move has arrived where the lift reports idle within this of the target."""


class LiftFaultError(DeviceError):
    """The lift reports a fault of its own (drive, brake, end switch)."""


class SerialLift(SerialDriver, Lift):
    """The lift at ``config`` (its port and expected serial number)."""

    MODEL = MODEL

    def __init__(self, config: SerialDevice, name: str = "lift") -> None:
        super().__init__(config, name)
        self._travel = (0.0, 0.0)

    @property
    def travel_mm(self) -> tuple[float, float]:
        return self._travel

    def _set_up(self) -> None:
        self._travel = self._line.query("TRAVEL?", lambda w: (float(w[0]), float(w[1])), "TRAVEL")

    def _make_safe(self) -> None:
        try:
            self.stop()
        except DeviceError:
            pass

    def move_to(self, height_mm: float, *, timeout_s: float = 120.0) -> None:
        self._require_connected()
        low, high = self._travel
        if not low <= height_mm <= high:
            raise LiftLimitError(
                self.name,
                f"{height_mm:.0f} mm is outside {low:.0f}-{high:.0f} mm",
                "Choose a lift height within the travel.",
            )
        self._line.command(f"MOVE {height_mm:.1f}")
        deadline = time.monotonic() + timeout_s
        try:
            self._wait_for_arrival(height_mm, deadline)
        except BaseException:
            self.stop()
            raise

    def _wait_for_arrival(self, height_mm: float, deadline: float) -> None:
        while time.monotonic() < deadline:
            state = self._line.query("STATE?", lambda words: words, "STATE")
            if state[0] == "FAULT":
                raise LiftFaultError(
                    self.name,
                    f"reports fault {' '.join(state[1:]) or '?'}",
                    "Clear the fault at the lift's controller, then resume.",
                )
            if state[0] == "IDLE" and abs(self.height_mm() - height_mm) <= ARRIVED_WITHIN_MM:
                return
            time.sleep(POLL_S)
        raise DeviceTimeoutError(
            self.name,
            f"did not report arrival at {height_mm:.0f} mm in time; stopped",
            "Check the lift for an obstacle or a slipping drive.",
        )

    def height_mm(self) -> float:
        self._require_connected()
        return self._line.query("POS?", lambda words: float(words[0]), "POS")

    def stop(self) -> None:
        self._line.command("STOP")
