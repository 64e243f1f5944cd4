"""Choosing the cell: the virtual cell (the default a newcomer meets) or real hardware.

The one module outside ``cell/sim`` that imports the simulator, and only when the user chose it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from cell.calibrate.artefacts import CharucoSpec, PatchChartSpec
from cell.devices.bundle import CellDevices
from cell.site.model import Site
from headdriver.scan import Scan


class HardwareUnavailableError(RuntimeError):
    """The real drivers are not part of this version."""


class Stagehand(Protocol):
    """What the virtual cell offers jobs beyond its devices: it puts artefacts up in the virtual
    room and takes them down, as an operator would."""

    def place_charuco(self, T_room_board: np.ndarray, spec: CharucoSpec | None = None) -> None:
        """The ChArUco board at ``T_room_board`` (4, 4), its OpenCV board frame."""

    def place_colour_chart(
        self, T_head_chart: np.ndarray, spec: PatchChartSpec | None = None
    ) -> None:
        """A chart (default the ColorChecker) where ``T_head_chart`` (4, 4) asks, a little off."""

    def place_verification_artefact(self, kind: str, T_head_artefact: np.ndarray) -> str:
        """A ``sphere``, ``ball-bar`` or ``plane`` at ``T_head_artefact``; its name."""

    def remove_artefact(self, name: str) -> None:
        """Take the artefact ``name`` down."""


class Referee(Protocol):
    """Scores what the cell believes against the virtual truth: for reports, benchmarks and tests
    only; processing never holds one."""

    def true_T_room_head(self) -> np.ndarray:
        """(4, 4) where the head really is now."""

    def true_T_flange_head(self) -> np.ndarray:
        """(4, 4) the head as mounted on the flange."""

    def pose_chain_report(self, pose_record: dict) -> dict[str, float]:
        """Errors of a capture's believed pose chain."""

    def hand_eye_error(self, T_flange_head: np.ndarray) -> tuple[float, float]:
        """(translation mm, rotation deg) of an estimated ``T_flange_head``."""

    def head_clearance_mm(self, site: Site) -> float:
        """The head's true clearance from the site's walls and ceilings now."""

    def relief_report(self, scan: Scan, section: str) -> dict[str, float]:
        """A scan taken at the current pose against the section's true relief."""

    def alignment_scores(
        self, aligned: dict, true_T_room_head: dict[str, list], section: str
    ) -> dict:
        """An alignment report scored against the heads' true poses."""

    def surface_lab(self, points: np.ndarray) -> np.ndarray:
        """(n, 3) true documentary CIELab at room points (n, 3); NaN off the sections."""

    def glossy_pixels(self, camera: int, section: str) -> np.ndarray:
        """(h, w) bool: pixels of ``camera`` that see a glossy finish of the section now."""

    def finish_names(self, section: str) -> tuple[str, ...]:
        """The section's finishes, by the index :meth:`finish_pixels` gives."""

    def finish_pixels(self, camera: int, section: str) -> np.ndarray:
        """(h, w) int8: the finish each pixel of ``camera`` sees on the section; -1 elsewhere."""


@dataclass(frozen=True)
class OpenedCell:
    """The devices (not connected) and, on the virtual cell only, its stagehand and referee."""

    devices: CellDevices
    stagehand: Stagehand | None
    referee: Referee | None


@dataclass(frozen=True)
class VirtualCell:
    """The virtual cell's devices (not connected), stagehand and referee."""

    devices: CellDevices
    stagehand: Stagehand
    referee: Referee


def open_cell(
    site: Site,
    *,
    sim: bool,
    scale: float = 1.0,
    seed: int | None = None,
    hardware: Path | None = None,
) -> OpenedCell:
    """The cell the user chose: the virtual one (rendering at ``scale`` with ``seed``), or the
    real one of the ``hardware`` file."""
    if sim:
        virtual = open_virtual_cell(site, scale=scale, seed=seed)
        return OpenedCell(virtual.devices, virtual.stagehand, virtual.referee)
    if hardware is None:
        raise HardwareUnavailableError(
            "no hardware file: give --hardware FILE for the real cell (docs/hardware-file.md), "
            "or run with --sim to use the virtual cell"
        )
    from cell.hardware.file import load_hardware

    load_hardware(hardware)
    raise HardwareUnavailableError(
        f"{hardware}: this version drives the lift and the light controller "
        f"(`cell doctor --hardware {hardware}` checks them and the arm's controller), but not yet "
        "the arm, the cameras or the projector; run with --sim to use the virtual cell"
    )


def open_virtual_cell(site: Site, *, scale: float = 1.0, seed: int | None = None) -> VirtualCell:
    """The virtual cell for ``site`` (default seed: the virtual cell's own)."""
    from cell.sim.scoring.referee import VirtualReferee
    from cell.sim.stagehand import VirtualStagehand
    from cell.sim.virtual_cell import DEFAULT_SEED, build_virtual_cell

    devices, truth = build_virtual_cell(
        site, scale=scale, seed=DEFAULT_SEED if seed is None else seed
    )
    return VirtualCell(devices, VirtualStagehand(truth), VirtualReferee(truth))
