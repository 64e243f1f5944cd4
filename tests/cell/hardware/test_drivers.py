"""The lift and light controller drivers against their emulated devices: they check what they
are talking to, a lift move that never arrives is stopped at its timeout, a drive fault is
reported with a stop, and the lights are left off."""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest

from cell.design import LIGHT_NAMES
from cell.devices.lift import LiftLimitError
from cell.hardware.file import SerialDevice
from cell.hardware.lift import LiftFaultError, SerialLift
from cell.hardware.lights import SerialLights
from cell.hardware.serial_driver import WrongDeviceError
from cell.sim.emulators.line_device import LineDeviceEmulator
from cell.sim.emulators.serial_devices import LiftEmulator, LightsEmulator
from headdriver.device import DeviceError, DeviceTimeoutError


def _served(
    handler: Callable[[str], str | None], serial: str = "LIFT-0001"
) -> tuple[LineDeviceEmulator, SerialDevice]:
    emulator = LineDeviceEmulator(handler).start()
    return emulator, SerialDevice(emulator.url, serial, reply_timeout_s=0.2)


def test_a_lift_moves_and_reports_where_it_is() -> None:
    state = LiftEmulator()
    emulator, config = _served(state)
    lift = SerialLift(config)
    lift.connect(timeout_s=2.0)
    assert lift.travel_mm == (300.0, 5500.0)
    lift.move_to(1500.0, timeout_s=5.0)
    assert abs(lift.height_mm() - 1500.0) <= 1.0
    with pytest.raises(LiftLimitError):
        lift.move_to(9000.0)
    assert not any(c.startswith("MOVE 9000") for c in emulator.commands)
    lift.close()
    emulator.stop()


def test_a_move_that_never_arrives_is_stopped_at_its_timeout() -> None:
    state = LiftEmulator(stuck=True)
    emulator, config = _served(state)
    lift = SerialLift(config)
    lift.connect(timeout_s=2.0)
    started = time.monotonic()
    with pytest.raises(DeviceTimeoutError, match="did not report arrival"):
        lift.move_to(2500.0, timeout_s=0.5)
    assert 0.5 <= time.monotonic() - started < 1.5
    assert state.stops == 1
    lift.close()
    emulator.stop()


def test_a_drive_fault_is_reported_and_the_lift_stopped() -> None:
    state = LiftEmulator(fault="E12")
    emulator, config = _served(state)
    lift = SerialLift(config)
    lift.connect(timeout_s=2.0)
    with pytest.raises(LiftFaultError, match="E12"):
        lift.move_to(2500.0, timeout_s=2.0)
    assert state.stops == 1
    lift.close()
    emulator.stop()


def test_a_port_answering_as_another_device_is_refused() -> None:
    emulator, config = _served(LiftEmulator(serial="LIFT-0099"))
    with pytest.raises(WrongDeviceError, match="LIFT-0099, the hardware file expects LIFT-0001"):
        SerialLift(config).connect(timeout_s=2.0)
    emulator.stop()
    emulator, config = _served(LightsEmulator(serial="LIFT-0001", channels=LIGHT_NAMES))
    with pytest.raises(WrongDeviceError, match="answers as SCANCELL-LIGHTS, not SCANCELL-LIFT"):
        SerialLift(config).connect(timeout_s=2.0)
    emulator.stop()


def test_lights_switch_one_at_a_time_and_are_left_off() -> None:
    state = LightsEmulator(serial="LIGHTS-7", channels=LIGHT_NAMES)
    emulator, config = _served(state, "LIGHTS-7")
    lights = SerialLights(config, LIGHT_NAMES)
    lights.connect(timeout_s=2.0)
    lights.switch_on("head-left")
    assert lights.lit() == "head-left" == state.lit
    with pytest.raises(DeviceError, match="no light named 'torch'"):
        lights.switch_on("torch")
    lights.close()
    assert state.lit is None and state.switched[-1] == "OFF"
    emulator.stop()


def test_a_controller_without_the_designs_channels_is_refused() -> None:
    emulator, config = _served(
        LightsEmulator(serial="LIGHTS-7", channels=LIGHT_NAMES[:4]), "LIGHTS-7"
    )
    with pytest.raises(WrongDeviceError, match="no channel column-lower-left, column-lower-right"):
        SerialLights(config, LIGHT_NAMES).connect(timeout_s=2.0)
    emulator.stop()
