"""The arm's pre-flight against an emulated controller, each test on its own loopback address
(UR's ports are fixed): it reads the controller's facts, and a controller that accepts and
never answers, or is not there, is a clear error within its deadline."""

from __future__ import annotations

import time

import pytest

from cell.hardware.ur_preflight import preflight
from cell.sim.emulators.ur_controller import URControllerEmulator
from headdriver.device import DeviceTimeoutError


def test_a_controller_that_answers_gives_its_facts() -> None:
    emulator = URControllerEmulator("127.0.0.21").start()
    try:
        facts = preflight("127.0.0.21")
    finally:
        emulator.stop()
    assert facts.banner.startswith("Connected: Universal Robots Dashboard Server")
    assert (
        facts.polyscope_version.startswith("URSoftware 5.") and facts.serial_number == "20235500001"
    )


def test_a_controller_that_never_answers_fails_within_its_deadline() -> None:
    emulator = URControllerEmulator("127.0.0.22", mode="silent").start()
    started = time.monotonic()
    try:
        with pytest.raises(DeviceTimeoutError, match="RTDE port accepts but does not answer"):
            preflight("127.0.0.22", deadline_s=0.3)
    finally:
        emulator.stop()
    assert time.monotonic() - started < 0.3 + 1.0


def test_no_controller_at_the_address_says_what_to_check() -> None:
    with pytest.raises(DeviceTimeoutError, match="cannot reach the RTDE port 127.0.0.23:30004"):
        preflight("127.0.0.23", deadline_s=0.3)
