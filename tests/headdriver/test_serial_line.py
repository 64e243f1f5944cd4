"""The serial line against an emulated device on a socket and on a pty: every fault comes
back as a device error of its kind, queries are retried, commands never."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from cell.sim.emulators.line_device import FaultPlan, LineDeviceEmulator
from headdriver.device import DeviceTimeoutError, GarbledReplyError
from headdriver.serial_line import DeviceRefusedError, SerialLine

REPLIES = {"ID?": "ID TEST S1 1.0", "GO": "OK", "BAD": "ERR 7 not allowed", "NUM?": "NUM abc"}
TIMEOUT_S = 0.2


def _handler(command: str) -> str | None:
    return REPLIES.get(command, "ERR 1 unknown")


@pytest.fixture(params=["socket", "pty"])
def device(request: pytest.FixtureRequest) -> Iterator[tuple[LineDeviceEmulator, SerialLine]]:
    emulator = LineDeviceEmulator(_handler, transport=request.param).start()
    line = SerialLine("test", emulator.url, reply_timeout_s=TIMEOUT_S, query_retries=1)
    line.open()
    yield emulator, line
    line.close()
    emulator.stop()


def _ident(line: SerialLine) -> list[str]:
    return line.query("ID?", lambda words: words, "ID")


def test_a_query_returns_the_parsed_reply(device) -> None:
    _, line = device
    assert _ident(line) == ["TEST", "S1", "1.0"]


@pytest.mark.parametrize(
    "fault, error",
    [
        ("silence", DeviceTimeoutError),
        ("garbage", GarbledReplyError),
        ("partial", GarbledReplyError),
    ],
)
def test_each_fault_is_its_own_error_and_a_query_is_asked_again(device, fault, error) -> None:
    emulator, line = device
    emulator.faults.at.update({0: fault, 1: fault})
    started = time.monotonic()
    with pytest.raises(error):
        _ident(line)
    assert emulator.commands == ["ID?", "ID?"], "one retry, then the error"
    assert time.monotonic() - started < 2 * TIMEOUT_S + 0.5
    emulator.faults.at[2] = fault
    assert _ident(line) == ["TEST", "S1", "1.0"], "the retry gets the answer"


def test_a_command_is_never_sent_twice(device) -> None:
    emulator, line = device
    emulator.faults.at[0] = "silence"
    with pytest.raises(DeviceTimeoutError, match="did not answer 'GO'"):
        line.command("GO")
    assert emulator.commands == ["GO"]


def test_a_refusal_and_an_unparsable_reply_are_device_errors(device) -> None:
    _, line = device
    with pytest.raises(DeviceRefusedError, match="7: not allowed"):
        line.command("BAD")
    with pytest.raises(GarbledReplyError, match="NUM abc"):
        line.query("NUM?", lambda words: float(words[0]), "NUM")


def test_an_unplugged_cable_is_a_timeout_and_stays_one(device) -> None:
    emulator, line = device
    emulator.unplug()
    time.sleep(0.2)
    with pytest.raises(DeviceTimeoutError):
        _ident(line)
    with pytest.raises(DeviceTimeoutError, match="not open"):
        _ident(line)


def test_a_port_that_is_not_there_says_so() -> None:
    line = SerialLine("test", "/dev/does-not-exist", reply_timeout_s=TIMEOUT_S)
    with pytest.raises(DeviceTimeoutError, match="cannot open /dev/does-not-exist"):
        line.open()


def test_random_faults_are_all_classified() -> None:
    plan = FaultPlan(rate=0.2, seed=3)
    emulator = LineDeviceEmulator(_handler, faults=plan).start()
    line = SerialLine("test", emulator.url, reply_timeout_s=0.05, query_retries=0)
    line.open()
    outcomes = []
    for _ in range(60):
        try:
            _ident(line)
            outcomes.append("ok")
        except (DeviceTimeoutError, GarbledReplyError) as exc:
            outcomes.append(type(exc).__name__)
    line.close()
    emulator.stop()
    assert outcomes.count("ok") == 60 - len(plan.injected) and plan.injected
