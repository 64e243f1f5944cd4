"""Base class and errors shared by every device of the cell.

A constructor does no I/O and connecting is explicit (:class:`Device`); every error names the
device and what to do about it.
"""

from __future__ import annotations

import abc
from types import TracebackType

DEFAULT_CONNECT_TIMEOUT_S = 10.0


class DeviceError(RuntimeError):
    """A device failed. The message names the device, the problem and the fix."""

    def __init__(self, device: str, problem: str, fix: str) -> None:
        super().__init__(f"{device}: {problem}. {fix}")
        self.device = device
        self.problem = problem
        self.fix = fix


class DeviceNotConnectedError(DeviceError):
    """A command was sent to a device before :meth:`Device.connect` succeeded."""


class DeviceTimeoutError(DeviceError):
    """The device did not answer within its timeout (cable, power, port, address)."""


class GarbledReplyError(DeviceError):
    """The device answered with something that does not parse (noise on a serial line)."""


class Device(abc.ABC):
    """A device with an explicit connection.

    In the manner of ophyd-async: a constructor does no I/O; :meth:`connect` is explicit,
    takes a timeout and is where a driver opens its port, socket or worker process; a
    simulated twin implements the same interface.

    Subclasses implement :meth:`_connect` and :meth:`_close`; commands call
    :meth:`_require_connected` first. ``with device:`` does not connect (connecting needs a
    timeout decision); it guarantees :meth:`close`, which puts the device in its safe state.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self._connected = False

    @property
    def connected(self) -> bool:
        return self._connected

    def connect(self, timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S) -> None:
        """Open the link to the device; raise :class:`DeviceTimeoutError` after ``timeout_s``."""
        if timeout_s <= 0:
            raise ValueError(f"{self.name}: timeout_s must be positive, got {timeout_s}")
        self._connect(timeout_s)
        self._connected = True

    def close(self) -> None:
        """Put the device in its safe state and release it. Safe to call more than once."""
        if self._connected:
            try:
                self._close()
            finally:
                self._connected = False

    def _require_connected(self) -> None:
        if not self._connected:
            raise DeviceNotConnectedError(
                self.name, "not connected", "Call connect(timeout_s=...) before using it."
            )

    @abc.abstractmethod
    def _connect(self, timeout_s: float) -> None: ...

    @abc.abstractmethod
    def _close(self) -> None: ...

    def __enter__(self) -> Device:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "connected" if self._connected else "not connected"
        return f"<{type(self).__name__} {self.name!r} ({state})>"
