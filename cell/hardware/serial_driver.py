"""A driver of a device on a serial line: it opens the line, checks what the device says it
is (``ID?`` -> ``ID <model> <serial> <firmware>``) against the hardware file before anything
else, and leaves the device safe when it closes."""

from __future__ import annotations

import abc
from dataclasses import dataclass

from cell.hardware.file import SerialDevice
from headdriver.device import Device, DeviceError
from headdriver.serial_line import SerialLine


class WrongDeviceError(DeviceError):
    """A port answers, but as another device than the hardware file names."""


@dataclass(frozen=True)
class Identity:
    model: str
    serial: str
    firmware: str


def identify(line: SerialLine, config: SerialDevice, model: str) -> Identity:
    """Ask the device on ``line`` what it is; WrongDeviceError unless it is ``model`` with the
    serial number of ``config``."""
    identity = line.query("ID?", lambda words: Identity(words[0], words[1], words[2]), "ID")
    if identity.model != model:
        raise WrongDeviceError(
            line.device,
            f"{config.port} answers as {identity.model}, not {model}",
            "Check which port the device is on and correct the hardware file.",
        )
    if identity.serial != config.serial:
        raise WrongDeviceError(
            line.device,
            f"serial number {identity.serial}, the hardware file expects {config.serial}",
            "Connect the right device, or correct its serial in the hardware file.",
        )
    return identity


def line_for(name: str, config: SerialDevice) -> SerialLine:
    """The serial line a driver talks to ``config``'s device through (not yet open)."""
    return SerialLine(
        name, config.port, baudrate=config.baudrate, reply_timeout_s=config.reply_timeout_s
    )


class SerialDriver(Device):
    """A device of ``MODEL`` at ``config`` (its port and serial number). Subclasses read what
    they need once identified (:meth:`_set_up`) and say how to leave the device safe
    (:meth:`_make_safe`); a failed connection closes the line again."""

    MODEL = ""

    def __init__(self, config: SerialDevice, name: str) -> None:
        super().__init__(name)
        self.config = config
        self._line = line_for(name, config)
        self.identity: Identity | None = None

    def _connect(self, timeout_s: float) -> None:
        self._line.open()
        try:
            self.identity = identify(self._line, self.config, self.MODEL)
            self._set_up()
        except BaseException:
            self._line.close()
            raise

    def _close(self) -> None:
        try:
            self._make_safe()
        finally:
            self._line.close()

    @abc.abstractmethod
    def _set_up(self) -> None:
        """Read what the driver needs from the identified device."""

    @abc.abstractmethod
    def _make_safe(self) -> None:
        """Leave the device safe before the line closes."""
