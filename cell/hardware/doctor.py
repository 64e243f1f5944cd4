"""`cell doctor --hardware FILE`: each device of the hardware file reached and asked what it
is, without moving anything; a failure says what to fix."""

from __future__ import annotations

from dataclasses import dataclass

from cell.design import LIGHT_NAMES
from cell.hardware.file import HardwareFile
from cell.hardware.lift import SerialLift
from cell.hardware.lights import SerialLights
from cell.hardware.serial_driver import SerialDriver
from cell.hardware.ur_preflight import preflight
from headdriver.device import Device, DeviceError

CONNECT_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class DeviceCheck:
    """One device: ``ok``, and what it answered or what went wrong and the fix."""

    device: str
    ok: bool
    detail: str


def check_hardware(hardware: HardwareFile) -> list[DeviceCheck]:
    """Every device the hardware file names, checked in turn; nothing moves (the lift and the
    lights are only asked, and the lights left off)."""
    checks = []
    if hardware.arm is not None:
        checks.append(_check_arm(hardware.arm.host))
    if hardware.lift is not None:
        checks.append(_check_serial(SerialLift(hardware.lift)))
    if hardware.lights is not None:
        checks.append(_check_serial(SerialLights(hardware.lights, LIGHT_NAMES)))
    return checks


def _check_arm(host: str) -> DeviceCheck:
    try:
        facts = preflight(host)
    except DeviceError as exc:
        return DeviceCheck("arm", False, str(exc))
    return DeviceCheck(
        "arm", True, f"{host}: {facts.polyscope_version}, serial {facts.serial_number}"
    )


def _check_serial(device: SerialDriver) -> DeviceCheck:
    try:
        device.connect(timeout_s=CONNECT_TIMEOUT_S)
    except DeviceError as exc:
        return DeviceCheck(device.name, False, str(exc))
    identity = device.identity
    _quiet_close(device)
    detail = (
        f"{device.config.port}: {identity.model} {identity.serial}, firmware {identity.firmware}"
        if identity
        else ""
    )
    return DeviceCheck(device.name, True, detail)


def _quiet_close(device: Device) -> None:
    try:
        device.close()
    except DeviceError:
        pass
