"""Pose checks before the arm moves: reach, joint limits and clearance from the walls (robot
``base`` frame, mm).

:func:`check_pose` is the only way to make a :class:`CheckedPose`, and the arm interface
accepts nothing else, so no pose reaches the arm unchecked.
"""

from __future__ import annotations

import contextvars
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from planning.kinematics import ArmKinematics

RejectReason = Literal["out_of_reach", "joint_limits", "clearance"]
_ISSUING = contextvars.ContextVar("scancell_check_pose_issuing", default=False)


def _frozen_array(values: np.ndarray, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A read-only float64 copy of ``values``, after checking its shape and finiteness."""
    arr = np.array(values, dtype=float)
    if arr.shape != shape and not (shape[0] == -1 and arr.ndim == 2 and arr.shape[1:] == shape[1:]):
        raise ValueError(f"{what} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} contains non-finite values")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class WallPlane:
    """A wall (or ceiling, floor) plane in the base frame.

    ``point_mm`` (3,) lies on the plane; ``normal`` (3,) is normalised here and points into
    the free room side (towards the arm); ``relief_envelope_mm`` is how far decorations
    (carvings, frames, mouldings) stand out of the plane.
    """

    name: str
    point_mm: np.ndarray
    normal: np.ndarray
    relief_envelope_mm: float = 0.0

    def __post_init__(self) -> None:
        normal = _frozen_array(self.normal, (3,), f"wall {self.name!r} normal")
        length = float(np.linalg.norm(normal))
        if length < 1e-9:
            raise ValueError(f"wall {self.name!r}: normal must be non-zero")
        object.__setattr__(self, "normal", _frozen_array(normal / length, (3,), "normal"))
        object.__setattr__(self, "point_mm", _frozen_array(self.point_mm, (3,), "point_mm"))
        if self.relief_envelope_mm < 0:
            raise ValueError(f"wall {self.name!r}: relief_envelope_mm must be >= 0")

    def distance_mm(self, points_mm: np.ndarray) -> np.ndarray:
        """Signed distances (n,) of points (n, 3) from the plane; > 0 on the room side."""
        return (np.asarray(points_mm, dtype=float) - self.point_mm) @ self.normal


@dataclass(frozen=True, eq=False)
class HeadEnvelope:
    """Points (k, 3), flange frame, mm, whose convex hull encloses the head and the wrist.

    Against a plane the nearest point of a convex hull is one of its vertices, so the
    corners of a box suffice for the clearance check.
    """

    points_flange_mm: np.ndarray

    def __post_init__(self) -> None:
        pts = _frozen_array(self.points_flange_mm, (-1, 3), "points_flange_mm")
        object.__setattr__(self, "points_flange_mm", pts)

    @classmethod
    def box(
        cls,
        *,
        length_mm: float = 260.0,
        width_mm: float = 520.0,
        height_mm: float = 200.0,
        behind_mm: float = 150.0,
    ) -> HeadEnvelope:
        """The 8 corners of a box: x in +-width/2, y in +-height/2, z in [-behind, length].

        Defaults fit the nominal head (cameras about 400 mm apart for 20-25 deg at 500 mm,
        housings included) on the flange (+z, out of the flange) and UR's wrist 3 behind it.
        """
        xs, ys = (-width_mm / 2, width_mm / 2), (-height_mm / 2, height_mm / 2)
        corners = [(x, y, z) for x in xs for y in ys for z in (-behind_mm, length_mm)]
        return cls(np.array(corners, dtype=float))

    def points_base_mm(self, T_base_flange: np.ndarray) -> np.ndarray:
        """The envelope points in the base frame, (k, 3) float64 mm."""
        T = np.asarray(T_base_flange, dtype=float)
        return self.points_flange_mm @ T[:3, :3].T + T[:3, 3]


@dataclass(frozen=True, eq=False)
class CheckedPose:
    """A flange pose that passed :func:`check_pose`; nothing else can construct one
    (construction outside it, ``dataclasses.replace`` included, raises TypeError).

    ``T_base_flange`` (4, 4) float64 mm and ``joints_rad`` (6,) are read-only copies;
    ``min_clearance_mm`` is the smallest margin beyond the relief envelope of any wall,
    ``nearest_wall`` that wall's name.
    """

    T_base_flange: np.ndarray
    joints_rad: np.ndarray
    min_clearance_mm: float
    nearest_wall: str

    def __post_init__(self) -> None:
        if not _ISSUING.get():
            raise TypeError("a CheckedPose is made only by planning.safety.check_pose(...)")
        object.__setattr__(self, "T_base_flange", _frozen_array(self.T_base_flange, (4, 4), "T"))
        object.__setattr__(self, "joints_rad", _frozen_array(self.joints_rad, (6,), "joints"))


class PoseRejected(ValueError):
    """A pose failed its check; ``reason`` is "out_of_reach", "joint_limits" or "clearance"."""

    def __init__(self, reason: RejectReason, message: str) -> None:
        super().__init__(message)
        self.reason = reason


def describe_pose(T_base_flange: np.ndarray, *, label: str = "pose") -> str:
    """``label`` with its flange position (mm) and tool axis, for messages."""
    T = np.asarray(T_base_flange, dtype=float)
    x, y, z = T[:3, 3]
    ax, ay, az = T[:3, 2]
    return f"{label} at ({x:.1f}, {y:.1f}, {z:.1f}) mm, tool axis ({ax:.2f}, {ay:.2f}, {az:.2f})"


def _elbow_up(origins: np.ndarray) -> bool:
    """Whether the elbow (frame 2 origin) is above the line shoulder (1) to wrist 1 (3)."""
    shoulder, elbow, wrist = origins[1], origins[2], origins[3]
    span = wrist - shoulder
    t = np.clip(np.dot(elbow - shoulder, span) / max(float(span @ span), 1e-12), 0.0, 1.0)
    return bool(elbow[2] > shoulder[2] + t * (wrist[2] - shoulder[2]))


def _wrist_away(origins: np.ndarray) -> bool:
    """Whether wrist 2 (frame 4 origin) is farther from the shoulder than wrist 3 (frame 5)."""
    return bool(np.linalg.norm(origins[4] - origins[1]) >= np.linalg.norm(origins[5] - origins[1]))


def preferred_solution(
    solutions: np.ndarray, *, kinematics: ArmKinematics, reference_joints_rad: np.ndarray | None
) -> np.ndarray:
    """The solution (6,) to use from ``solutions`` (k >= 1, 6).

    With a reference: the nearest in joint space. Without: elbow up, then wrist away (the
    wrist reaching out rather than folded back), then the smallest joint angles.
    """
    if reference_joints_rad is not None:
        ref = np.asarray(reference_joints_rad, dtype=float).reshape(6)
        return solutions[np.argmin(np.sum((solutions - ref) ** 2, axis=1))]

    # elbow and wrist are the same for a solution and its 2 pi wraps: rank the (at most 8)
    # distinct configurations once, then the wraps by their joint angles
    principal = np.round(np.mod(solutions + np.pi, 2 * np.pi) - np.pi, 9)
    configurations, which = np.unique(principal, axis=0, return_inverse=True)
    classes = np.array(
        [
            [not _elbow_up(origins), not _wrist_away(origins)]
            for origins in (kinematics.link_origins(q) for q in configurations)
        ]
    )[which.ravel()]
    order = np.lexsort((np.sum(solutions**2, axis=1), classes[:, 1], classes[:, 0]))
    return solutions[order[0]]


def _clearances(points: np.ndarray, walls: Sequence[WallPlane]) -> list[tuple[float, str]]:
    """(margin beyond the relief envelope, wall name) for each wall; points (n, 3) base mm."""
    return [(float(w.distance_mm(points).min() - w.relief_envelope_mm), w.name) for w in walls]


def check_pose(
    T_base_flange: np.ndarray,
    *,
    kinematics: ArmKinematics,
    walls: Sequence[WallPlane],
    envelope: HeadEnvelope,
    clearance_mm: float,
    reference_joints_rad: np.ndarray | None = None,
    label: str = "pose",
) -> CheckedPose:
    """Check reach, joint limits and wall clearance; return the pose ready for the arm.

    ``T_base_flange`` (4, 4) mm; walls in the base frame. The head envelope (in the base
    frame) and the arm's link origins must all stand ``clearance_mm`` in front of every
    wall's relief envelope. Raises :class:`PoseRejected` naming the pose and the fix.
    """
    if not walls:
        raise ValueError("check_pose needs the walls around the arm (in the base frame)")
    T = _frozen_array(T_base_flange, (4, 4), "T_base_flange")
    name = describe_pose(T, label=label)
    principal = kinematics.principal_inverse(T)
    if len(principal) == 0:
        raise PoseRejected(
            "out_of_reach",
            f"{name} is out of the arm's reach; move it "
            "closer to the arm, or move the lift or the platform",
        )
    solutions = kinematics.wrapped(principal)
    if len(solutions) == 0:
        raise PoseRejected(
            "joint_limits",
            f"{name} needs joint angles outside the joint "
            "limits; tilt or turn the head differently or move the platform",
        )
    joints = preferred_solution(
        solutions, kinematics=kinematics, reference_joints_rad=reference_joints_rad
    )
    points = np.vstack([envelope.points_base_mm(T), kinematics.link_origins(joints)])
    margin, wall = min(_clearances(points, walls))
    if margin < clearance_mm:
        raise PoseRejected(
            "clearance",
            f"{name} comes within {margin:.0f} mm of wall "
            f"{wall!r}'s relief (needs {clearance_mm:.0f} mm); pull the pose "
            "back from the wall or reduce its tilt",
        )
    return _issue(T, joints, margin, wall)


def _issue(T: np.ndarray, joints: np.ndarray, margin_mm: float, wall: str) -> CheckedPose:
    """Construct a CheckedPose; only check_pose calls this (also blocks dataclasses.replace)."""
    token = _ISSUING.set(True)
    try:
        return CheckedPose(T, joints, margin_mm, wall)
    finally:
        _ISSUING.reset(token)
