"""The light controller's driver over its serial line protocol (docs/serial-protocols.md,
"Light controller"): six channels by name, at most one on."""

from __future__ import annotations

from cell.hardware.file import SerialDevice
from cell.hardware.serial_driver import SerialDriver, WrongDeviceError
from headdriver.device import DeviceError
from headdriver.interfaces import Lights

MODEL = "SCANCELL-LIGHTS"


class SerialLights(SerialDriver, Lights):
    """The controller at ``config``, switching the lights ``names`` (the cell's design)."""

    MODEL = MODEL

    def __init__(self, config: SerialDevice, names: tuple[str, ...], name: str = "lights") -> None:
        super().__init__(config, name)
        self._names = tuple(names)

    @property
    def names(self) -> tuple[str, ...]:
        return self._names

    def _set_up(self) -> None:
        channels = self._line.query("CHANNELS?", tuple, "CHANNELS")
        missing = sorted(set(self._names) - set(channels))
        if missing:
            raise WrongDeviceError(
                self.name,
                f"has no channel {', '.join(missing)} (it has {', '.join(channels)})",
                "Wire the lights as the cell's design names them.",
            )
        self.all_off()

    def _make_safe(self) -> None:
        self.all_off()

    def switch_on(self, name: str) -> None:
        self._require_connected()
        if name not in self._names:
            raise DeviceError(
                self.name,
                f"has no light named {name!r} (lights: {', '.join(self._names)})",
                "Use the light names of the cell's design.",
            )
        self._line.command(f"ON {name}")

    def all_off(self) -> None:
        self._line.command("OFF")

    def lit(self) -> str | None:
        self._require_connected()
        lit = self._line.query("LIT?", lambda words: words[0], "LIT")
        return None if lit == "NONE" else lit
