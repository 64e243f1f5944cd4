"""`cell doctor --hardware FILE` reaches every device of the file without moving anything, and
says which one is wrong and what to fix."""

from __future__ import annotations

import json
from pathlib import Path

from cell.cli.main import main
from cell.design import LIGHT_NAMES
from cell.sim.emulators.line_device import LineDeviceEmulator
from cell.sim.emulators.serial_devices import LiftEmulator, LightsEmulator
from cell.sim.emulators.ur_controller import URControllerEmulator


def test_every_device_is_checked_and_a_wrong_one_named(tmp_path: Path, capsys) -> None:
    arm = URControllerEmulator("127.0.0.24").start()
    lift_state = LiftEmulator(serial="LIFT-0042")
    lift = LineDeviceEmulator(lift_state).start()
    lights = LineDeviceEmulator(LightsEmulator(serial="LIGHTS-0099", channels=LIGHT_NAMES)).start()
    path = tmp_path / "hardware.toml"
    path.write_text(
        'schema = 1\nname = "cell-1"\n[arm]\nhost = "127.0.0.24"\n'
        f'[lift]\nport = "{lift.url}"\nserial = "LIFT-0042"\n'
        f'[lights]\nport = "{lights.url}"\nserial = "LIGHTS-0007"\n'
    )
    try:
        code = main(["doctor", "--hardware", str(path), "--json"])
    finally:
        for emulator in (arm, lift, lights):
            emulator.stop()
    report = json.loads(capsys.readouterr().out)
    assert code == 1 and report["hardware_ok"] is False
    assert report["device arm"].startswith("ok: 127.0.0.24: URSoftware")
    assert (
        report["device lift"].startswith("ok: ")
        and "SCANCELL-LIFT LIFT-0042" in report["device lift"]
    )
    assert (
        report["device lights"].startswith("FAILED: ")
        and "expects LIGHTS-0007" in report["device lights"]
    )
    assert not any(c.startswith("MOVE") for c in lift.commands), "the doctor moves nothing"


def test_the_real_cell_without_its_drivers_says_so_in_one_line(tmp_path: Path, capsys) -> None:
    path = tmp_path / "hardware.toml"
    path.write_text('schema = 1\nname = "cell-1"\n')
    assert main(["capture", "--hardware", str(path), "--out", str(tmp_path / "c")]) == 2
    assert "not yet the arm, the cameras or the projector" in capsys.readouterr().err
    assert main(["capture", "--out", str(tmp_path / "c")]) == 2
    assert "give --hardware FILE" in capsys.readouterr().err
