"""Hardware files are read like site files: every field checked, errors naming the field."""

from __future__ import annotations

from pathlib import Path

import pytest

from cell.hardware.file import HardwareFileError, load_hardware

GOOD = """schema = 1
name = "cell-1"
[arm]
host = "192.168.1.10"
[lift]
port = "/dev/ttyUSB0"
serial = "LIFT-0042"
[lights]
port = "socket://127.0.0.1:5001"
serial = "LIGHTS-0007"
baudrate = 9600
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "hardware.toml"
    path.write_text(text)
    return path


def test_a_good_file_reads_back_what_it_says(tmp_path: Path) -> None:
    hardware = load_hardware(_write(tmp_path, GOOD))
    assert hardware.arm is not None and hardware.arm.host == "192.168.1.10"
    assert (
        hardware.lift is not None
        and hardware.lift.serial == "LIFT-0042"
        and hardware.lift.baudrate == 115200
    )
    assert hardware.lights is not None and hardware.lights.baudrate == 9600


@pytest.mark.parametrize(
    "change, field",
    [
        (('port = "/dev/ttyUSB0"\n', ""), "lift.port: is missing"),
        (("baudrate = 9600", "baudrate = 12"), "lights.baudrate: must be an integer >= 300"),
        (("[lift]", "[lift]\nspeed = 3"), "lift.speed: unknown field"),
        (("schema = 1", "schema = 2"), "schema: must be 1"),
    ],
)
def test_a_bad_field_is_named(tmp_path: Path, change: tuple[str, str], field: str) -> None:
    with pytest.raises(HardwareFileError, match=field):
        load_hardware(_write(tmp_path, GOOD.replace(*change)))


def test_a_missing_file_says_where_the_format_is(tmp_path: Path) -> None:
    with pytest.raises(HardwareFileError, match="docs/hardware-file.md"):
        load_hardware(tmp_path / "none.toml")
