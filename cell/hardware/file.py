"""The hardware file (``--hardware FILE.toml``, schema 1): where each real device is and what it
must answer to (model and serial), checked field by field like a site file."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from cell.fields import Fields, FileFieldError

SCHEMA_VERSION = 1


class HardwareFileError(FileFieldError):
    """A hardware file is malformed. The message names the file, the field and what is allowed."""


@dataclass(frozen=True)
class SerialDevice:
    """A device on a serial line: ``port`` any pyserial URL (``/dev/ttyUSB0``,
    ``socket://host:port``, a pty), ``serial`` the serial number it must report."""

    port: str
    serial: str
    baudrate: int = 115200
    reply_timeout_s: float = 0.5


@dataclass(frozen=True)
class ArmConfig:
    """The UR controller's address; RTDE, dashboard and script ports are UR's fixed ones."""

    host: str
    model: str = "UR10e"


@dataclass(frozen=True)
class HardwareFile:
    """A cell's hardware: its ``name``, the arm, and the serial devices present (None: absent)."""

    name: str
    path: str
    arm: ArmConfig | None
    lift: SerialDevice | None
    lights: SerialDevice | None


def load_hardware(path: Path | str) -> HardwareFile:
    """Read and check a hardware file; HardwareFileError naming the file and field."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise HardwareFileError(
            path, "(file)", "does not exist (see docs/hardware-file.md)"
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise HardwareFileError(path, "(syntax)", f"is not valid TOML: {exc}") from None
    top = Fields(path, "", data, HardwareFileError)
    schema = top.integer("schema")
    if schema != SCHEMA_VERSION:
        raise top.error("schema", f"must be {SCHEMA_VERSION}, got {schema}")
    hardware = HardwareFile(
        top.text("name"),
        str(path),
        _arm(top),
        _serial_device(top, "lift"),
        _serial_device(top, "lights"),
    )
    top.reject_unknown()
    return hardware


def _arm(top: Fields) -> ArmConfig | None:
    if "arm" not in top.table:
        top.get("arm", None)
        return None
    fields = top.sub("arm")
    arm = ArmConfig(fields.text("host"), fields.text("model", "UR10e"))
    fields.reject_unknown()
    return arm


def _serial_device(top: Fields, key: str) -> SerialDevice | None:
    if key not in top.table:
        top.get(key, None)
        return None
    fields = top.sub(key)
    device = SerialDevice(
        fields.text("port"),
        fields.text("serial"),
        fields.integer("baudrate", 115200, low=300),
        fields.number("reply_timeout_s", 0.5, low=0.01, high=30.0),
    )
    fields.reject_unknown()
    return device
