"""The platform on a real cell: it has no electronics, so its position is what the operator
confirmed, kept here."""

from __future__ import annotations

from cell.devices.platform import Platform, PlatformPosition


class OperatorPlatform(Platform):
    """The platform positions the operator confirms, the last one current."""

    def __init__(self, name: str = "platform") -> None:
        super().__init__(name)
        self._position: PlatformPosition | None = None

    def _connect(self, timeout_s: float) -> None:
        pass

    def _close(self) -> None:
        pass

    def confirm_position(self, position: PlatformPosition) -> None:
        self._require_connected()
        self._position = position

    def position(self) -> PlatformPosition | None:
        return self._position
