"""The virtual cell's referee: what the cell believes scored against the truth (reports,
benchmarks and tests only; implements :class:`cell.backends.Referee`)."""

from __future__ import annotations

import numpy as np

from cell.sim.scoring.alignment import score_alignment
from cell.sim.scoring.measurement import (
    pose_chain_report,
    relief_report,
    transform_error,
    true_head_clearance_mm,
)
from cell.sim.truth import SimTruth
from cell.site.model import Site
from headdriver.scan import Scan


class VirtualReferee:
    """Scores against ``truth``."""

    def __init__(self, truth: SimTruth) -> None:
        self._truth = truth

    def true_T_room_head(self) -> np.ndarray:
        return self._truth.rig_pose().T_room_head

    def true_T_flange_head(self) -> np.ndarray:
        return self._truth.head.T_flange_head

    def pose_chain_report(self, pose_record: dict) -> dict[str, float]:
        """Errors of a capture's believed pose chain (:func:`pose_chain_report`)."""
        return pose_chain_report(self._truth, pose_record)

    def hand_eye_error(self, T_flange_head: np.ndarray) -> tuple[float, float]:
        """(translation mm, rotation deg) of an estimated ``T_flange_head`` from the head as
        mounted."""
        return transform_error(T_flange_head, self._truth.head.T_flange_head)

    def head_clearance_mm(self, site: Site) -> float:
        return true_head_clearance_mm(self._truth, site)

    def relief_report(self, scan: Scan, section: str) -> dict[str, float]:
        return relief_report(self._truth, scan, section)

    def alignment_scores(
        self, aligned: dict, true_T_room_head: dict[str, list], section: str
    ) -> dict:
        """An alignment report scored against the heads' true poses, carried to the head
        frame of the measurements' calibration over ``section``'s true surface."""
        return score_alignment(aligned, true_T_room_head, self._truth.room.sections[section])

    def surface_lab(self, points: np.ndarray) -> np.ndarray:
        return self._truth.surface_lab(points)

    def glossy_pixels(self, camera: int, section: str) -> np.ndarray:
        return self._truth.glossy_pixels(camera, section)

    def finish_names(self, section: str) -> tuple[str, ...]:
        return self._truth.finish_names(section)

    def finish_pixels(self, camera: int, section: str) -> np.ndarray:
        return self._truth.finish_pixels(camera, section)
