"""Choosing the cell: the virtual cell (the default a newcomer meets) or real hardware.

This is the only module outside ``cell/sim`` that imports the simulator, and only when the
user chose it.
"""

from __future__ import annotations

from typing import Any

from cell.devices.bundle import CellDevices
from cell.site.model import Site


class HardwareUnavailableError(RuntimeError):
    """The real drivers are not part of this version."""


def open_cell(site: Site, *, sim: bool, scale: float = 1.0, seed: int | None = None) -> tuple[CellDevices, Any]:
    """Devices (not connected) and, on the virtual cell, its truth object (else None)."""
    if not sim:
        raise HardwareUnavailableError(
            "the drivers for the real arm, lift, projector, cameras and lights are not in this "
            "version of scancell yet; run with --sim to use the virtual cell"
        )
    from cell.sim.virtual_cell import DEFAULT_SEED, build_virtual_cell

    return build_virtual_cell(site, scale=scale, seed=DEFAULT_SEED if seed is None else seed)
