"""The virtual cell's stagehand: puts artefacts up in the virtual room as an operator mounts
them, and takes them down (implements :class:`cell.backends.Stagehand`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np
from scipy.spatial.transform import Rotation

from cell.calibrate.artefacts import CharucoSpec, PatchChartSpec, colorchecker_spec
from cell.sim.artefacts import (
    ArtefactSurface,
    PatchChart,
    ball_bar,
    charuco_board,
    flat_plane,
    sphere,
)
from cell.sim.truth import SimTruth

CHART_MOUNTING_EULER_DEG = (0.8, -0.6, 1.2)
CHART_MOUNTING_MM = (3.5, -2.5, 2.0)
"""How far off its asked pose the operator mounts a chart by the laser pointers."""


class VirtualStagehand:
    """Places artefacts in ``truth``'s room."""

    def __init__(self, truth: SimTruth) -> None:
        self._truth = truth

    def place_charuco(self, T_room_board: np.ndarray, spec: CharucoSpec | None = None) -> None:
        """Put the virtual ChArUco board up at ``T_room_board`` (as an operator mounts it)."""
        self._truth.room.place(charuco_board(T_room_board, spec or CharucoSpec()))

    def place_colour_chart(
        self, T_head_chart: np.ndarray, spec: PatchChartSpec | None = None
    ) -> None:
        """Put the ColorChecker (or another chart ``spec``) up in front of the head where
        ``T_head_chart`` (4, 4) asks: relative to where the head really is, a few mm and
        about a degree off."""
        mounting = np.eye(4)
        mounting[:3, :3] = Rotation.from_euler(
            "xyz", CHART_MOUNTING_EULER_DEG, degrees=True
        ).as_matrix()
        mounting[:3, 3] = CHART_MOUNTING_MM
        T_room_head = self._truth.rig_pose().T_room_head
        self._truth.room.place(
            PatchChart(T_room_head @ T_head_chart @ mounting, spec or colorchecker_spec())
        )

    def place_verification_artefact(self, kind: str, T_head_artefact: np.ndarray) -> str:
        """Put a VDI/VDE 2634-2 artefact (``sphere``, ``ball-bar`` or ``plane``, with its
        certified dimensions) at ``T_head_artefact`` from where the head really is; its name."""
        make = cast(
            dict[str, Callable[[np.ndarray], ArtefactSurface]],
            {"sphere": sphere, "ball-bar": ball_bar, "plane": flat_plane},
        )[kind]
        surface = make(self._truth.rig_pose().T_room_head @ T_head_artefact)
        self._truth.room.place(surface)
        return surface.name

    def remove_artefact(self, name: str) -> None:
        self._truth.room.remove(name)
