"""What aligning one measurement achieved: each stage's :class:`StageResult` and the whole
:class:`AlignmentResult` (the correction, fitness, RMSE, convergence and any flag)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from alignment.constraint import Constraint


@dataclass(frozen=True)
class StageResult:
    """One stage: ``fitness`` the fraction of source points with a correspondence, ``rmse_mm``
    the point-to-plane RMS over those correspondences, and the correction after it."""

    name: str
    fitness: float
    rmse_mm: float
    T_target_source: np.ndarray = field(repr=False)
    weak_directions: int = 0
    """How many of the six motions the overlap's geometry could not hold
    (:mod:`alignment.constraint`); a geometric stage leaves them where it started."""
    feature_agreement: float | None = None
    """Data layer: the correlation of the two measurements' texture features over the overlap
    once registered (1: they see the same texture there; near 0: the feature is noise)."""
    information: np.ndarray | None = field(default=None, repr=False)
    """(6, 6) what the final matches say about the motion
    (:func:`alignment.constraint.held_information`; the data layer adds what the texture says
    along the plane)."""
    constraint: Constraint | None = field(default=None, repr=False)
    """What the final matches' geometry holds (:func:`alignment.constraint.constraint_of`)."""


@dataclass(frozen=True)
class AlignmentResult:
    """The correction ``T_target_source`` (4, 4), the final ``fitness`` and ``rmse_mm``,
    whether the main ICP ``converged`` under its threshold, the last ``stage`` run, every
    stage's result, and ``flagged``: why the operator should look ("" when fine)."""

    T_target_source: np.ndarray
    fitness: float
    rmse_mm: float
    converged: bool
    stage: str
    stages: tuple[StageResult, ...]
    flagged: str = ""
    held_in_part: bool = False
    """Flagged only because the overlap holds too few of the six motions: along those it holds
    the result is sound (a pose graph may use them), along the others it stayed where it started."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, for a node's metadata."""
        return {
            "T_target_source": self.T_target_source.tolist(),
            "fitness": round(self.fitness, 4),
            "rmse_mm": round(self.rmse_mm, 5),
            "converged": self.converged,
            "stage": self.stage,
            "flagged": self.flagged,
            "held_in_part": self.held_in_part,
            "stages": [
                {
                    "name": s.name,
                    "fitness": round(s.fitness, 4),
                    "rmse_mm": round(s.rmse_mm, 5),
                    "weak_directions": s.weak_directions,
                }
                for s in self.stages
            ],
        }
