"""Whether a set of robot poses can determine a hand-eye transform at all: :func:`check_motion`
refuses one that cannot, before anything is solved. Every tolerance of the hand-eye calibration
is in :class:`HandEyeLimits`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from cell.devices.ur_pose import MIN_FLANGE_DISTANCE_MM


class HandEyeError(ValueError):
    """A hand-eye calibration that cannot give a right answer; the message says why and what to
    change."""


@dataclass(frozen=True)
class HandEyeLimits:
    """The tolerances of the hand-eye calibration, in one place.

        - ``min_poses``: usable poses (board seen by a camera) below which nothing is solved.
        - ``min_corners``: board corners a camera must see for its view to count.
        - ``min_pure_rotation_deg``: spread of orientation below which the set is pure translation.
        - ``min_axis_span_deg``: the orientations (rotation vectors from their mean) must span at
          least this, end to end, along each of two perpendicular axes (``±span/2`` about each).
        - ``methods_agree_mm``, ``methods_agree_deg``: how close a closed-form method must come to
          the median of all of them to count as agreeing; at least ``min_agreeing_methods`` must.
        - ``max_board_spread_mm``: above this RMS spread of the board's position in the base frame
          (one estimate per view) the poses and the images do not describe one rigid set-up
          (inverted or mis-scaled poses, a board that moved, a head loose on the flange). The
          arm's own absolute error (tenths of a millimetre) shows here too, and in the joint
          reprojection error (a few pixels at full resolution: 0.3 mm on the wall is 3 pixels),
          which is therefore reported, not limited.

    What the refinement assumes of the arm's and the detection's errors is
    :class:`cell.calibrate.hand_eye.solve.ArmAccuracy`.
    """

    min_poses: int = 6
    min_corners: int = 12
    min_pure_rotation_deg: float = 1.0
    min_axis_span_deg: float = 20.0
    methods_agree_mm: float = 5.0
    methods_agree_deg: float = 0.5
    min_agreeing_methods: int = 3
    max_board_spread_mm: float = 5.0


DEFAULT_LIMITS = HandEyeLimits()


def rotation_spans_deg(T_base_flanges: Sequence[np.ndarray]) -> np.ndarray:
    """(3,) end-to-end span (deg) of the flange orientations along their principal axes,
    largest first: the rotation vectors of each orientation relative to their mean,
    projected on the principal directions of those vectors."""
    rotations = Rotation.from_matrix(np.stack([np.asarray(T)[:3, :3] for T in T_base_flanges]))
    relative = (
        rotations.mean().inv() * rotations
    ).as_rotvec()  # (n, 3) rad, flange frame of the mean
    _, _, directions = np.linalg.svd(relative - relative.mean(axis=0), full_matrices=True)
    projected = relative @ directions.T
    return np.degrees(projected.max(axis=0) - projected.min(axis=0))


def check_units(T_base_flanges: Sequence[np.ndarray], T_head_boards: Sequence[np.ndarray]) -> None:
    """HandEyeError if a translation is too short to be in millimetres (metres passed)."""
    for name, poses in (("T_base_flange", T_base_flanges), ("T_head_board", T_head_boards)):
        short = [
            k
            for k, T in enumerate(poses)
            if np.linalg.norm(np.asarray(T)[:3, 3]) < MIN_FLANGE_DISTANCE_MM
        ]
        if short:
            raise HandEyeError(
                f"{name} of {len(short)} of {len(poses)} poses (first: pose {short[0] + 1}) is "
                f"under {MIN_FLANGE_DISTANCE_MM:g} mm "
                f"from its origin: metres, not millimetres (ur-rtde reports metres; convert with "
                f"cell.devices.ur_pose at the "
                f"driver's edge), or a mix of both"
            )


def check_motion(
    T_base_flanges: Sequence[np.ndarray],
    T_head_boards: Sequence[np.ndarray],
    limits: HandEyeLimits = DEFAULT_LIMITS,
) -> np.ndarray:
    """The rotation spans (3,) deg of a usable pose set; HandEyeError naming the problem for
    too few poses, poses not in millimetres, pure translation or rotation about one axis only.

    OpenCV's ``calibrateHandEye`` returns a wrong answer without complaint for such sets
    (rotation about one axis leaves the translation along that axis free; pure translation
    leaves the rotation free; too little rotation makes everything noise) and for poses in the
    wrong unit or inverted (docs/library-traps.md "OpenCV (4.14)")."""
    if len(T_base_flanges) != len(T_head_boards):
        raise HandEyeError(
            f"{len(T_base_flanges)} robot poses but {len(T_head_boards)} board poses: they must "
            f"pair up"
        )
    if len(T_base_flanges) < limits.min_poses:
        raise HandEyeError(
            f"only {len(T_base_flanges)} usable poses (the board seen with at least "
            f"{limits.min_corners} corners); "
            f"need {limits.min_poses}. Check the board is up and lit, and that the poses were not "
            f"refused"
        )
    check_units(T_base_flanges, T_head_boards)
    spans = rotation_spans_deg(T_base_flanges)
    if spans[0] < limits.min_pure_rotation_deg:
        raise HandEyeError(
            f"the poses differ by translation only (orientations within {spans[0]:.2f} deg): the "
            f"head's "
            "rotation on the flange cannot be found. Tilt the head about two axes between poses"
        )
    if spans[0] < limits.min_axis_span_deg:
        raise HandEyeError(
            f"too little rotation: the orientations span only {spans[0]:.1f} deg (need "
            f"{limits.min_axis_span_deg:g} "
            "deg about each of two axes; small rotations turn the arm's error into millimetres of "
            "hand-eye "
            "error). Tilt the head further between poses (the default plan tilts ±30 deg about two "
            "axes)"
        )
    if spans[1] < limits.min_axis_span_deg:
        raise HandEyeError(
            f"the poses rotate about one axis only (spans {spans[0]:.1f} and {spans[1]:.1f} deg "
            f"about the two main axes; "
            f"need {limits.min_axis_span_deg:g} deg about each of two): the offset along that axis "
            f"cannot be found. "
            "Add poses tilted about a second axis (the default plan tilts ±30 deg about two)"
        )
    return spans
