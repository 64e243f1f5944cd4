"""What a serial device says it is (``ID?`` -> ``ID <model> <serial> <firmware>``), checked
against what the hardware file expects before the device is used."""

from __future__ import annotations

from dataclasses import dataclass

from cell.hardware.file import SerialDevice
from headdriver.device import DeviceError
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
