"""Fault injection for the virtual devices: make the n-th command fail as hardware would."""

from __future__ import annotations

from typing import Literal

from headdriver.device import DeviceTimeoutError, GarbledReplyError

FaultKind = Literal["no_answer", "garbled"]


class FaultPlan:
    """Counts commands and raises the planned fault on the chosen one."""

    def __init__(self, device: str) -> None:
        self.device = device
        self.calls = 0
        self._planned: dict[int, FaultKind] = {}

    def inject(self, kind: FaultKind, *, on_call: int) -> None:
        """Make command number ``on_call`` (counted from 1, from now on) fail with ``kind``."""
        if kind not in ("no_answer", "garbled"):
            raise ValueError(f"unknown fault {kind!r}: use 'no_answer' or 'garbled'")
        self._planned[self.calls + on_call] = kind

    def tick(self) -> None:
        self.calls += 1
        kind = self._planned.pop(self.calls, None)
        if kind == "no_answer":
            raise DeviceTimeoutError(
                self.device,
                "did not answer within its timeout",
                "Check its cable and power, then reconnect; the run can resume.",
            )
        if kind == "garbled":
            raise GarbledReplyError(
                self.device,
                "sent a reply that does not parse",
                "Check the serial cable and baud rate; retry the command.",
            )
