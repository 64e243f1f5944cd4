"""The cell's serial devices as their line protocols describe them (docs/serial-protocols.md):
the lift and the light controller, each a handler for :class:`LineDeviceEmulator`, with the
device-level faults a real one has (a move that never arrives, a drive fault)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field


def _identity(model: str, serial: str) -> str:
    return f"ID {model} {serial} 1.2.0"


@dataclass
class LiftEmulator:
    """A lift of ``travel_mm`` moving at ``speed_mm_s``; ``stuck`` makes a move never arrive,
    ``fault`` makes the drive report that code. ``stops`` counts STOP commands."""

    serial: str = "LIFT-0001"
    travel_mm: tuple[float, float] = (300.0, 5500.0)
    speed_mm_s: float = 2000.0
    height_mm: float = 500.0
    stuck: bool = False
    fault: str | None = None
    stops: int = 0
    _move: tuple[float, float, float] | None = None

    def __call__(self, command: str) -> str | None:
        verb, _, argument = command.partition(" ")
        if verb == "ID?":
            return _identity("SCANCELL-LIFT", self.serial)
        if verb == "TRAVEL?":
            return f"TRAVEL {self.travel_mm[0]:.1f} {self.travel_mm[1]:.1f}"
        if verb == "POS?":
            return f"POS {self._now():.2f}"
        if verb == "STATE?":
            return self._state()
        if verb == "MOVE":
            return self._start(argument)
        if verb == "STOP":
            self.height_mm, self._move = self._now(), None
            self.stops += 1
            return "OK"
        return "ERR 1 unknown command"

    def _start(self, argument: str) -> str:
        try:
            target = float(argument)
        except ValueError:
            return "ERR 3 not a height"
        if not self.travel_mm[0] <= target <= self.travel_mm[1]:
            return "ERR 2 outside the travel"
        self.height_mm = self._now()
        self._move = (self.height_mm, target, time.monotonic())
        return "OK"

    def _now(self) -> float:
        if self._move is None:
            return self.height_mm
        start, target, since = self._move
        if self.stuck:
            return start
        travelled = self.speed_mm_s * (time.monotonic() - since)
        return (
            target
            if travelled >= abs(target - start)
            else start + travelled * (1 if target > start else -1)
        )

    def _state(self) -> str:
        if self.fault:
            return f"STATE FAULT {self.fault}"
        if self._move is not None and self._now() == self._move[1] and not self.stuck:
            self.height_mm, self._move = self._move[1], None
        return "STATE MOVING" if self._move is not None else "STATE IDLE"


@dataclass
class LightsEmulator:
    """A light controller with ``channels``; ``lit`` is the channel that is on (None: dark)."""

    serial: str = "LIGHTS-0001"
    channels: tuple[str, ...] = ()
    lit: str | None = None
    switched: list[str] = field(default_factory=list)

    def __call__(self, command: str) -> str | None:
        verb, _, argument = command.partition(" ")
        if verb == "ID?":
            return _identity("SCANCELL-LIGHTS", self.serial)
        if verb == "CHANNELS?":
            return "CHANNELS " + " ".join(self.channels)
        if verb == "LIT?":
            return f"LIT {self.lit or 'NONE'}"
        if verb == "ON" and argument in self.channels:
            self.lit = argument
        elif verb == "OFF":
            self.lit = None
        else:
            return "ERR 1 unknown command or channel"
        self.switched.append(command)
        return "OK"
