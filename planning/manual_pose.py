"""Manual poses: the head facing a spot the operator picked (a point and the surface normal
there, as a click in the viewer gives them), at the working distance, optionally tilted.
Checked like every other pose; refused with the reason when it cannot be done.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from planning.footprint import HeadField
from planning.safety import CheckedPose, check_pose
from planning.view_plan import StationContext, facing_pose

UP = np.array([0.0, 0.0, 1.0])
"""The base frame's up: head x is kept horizontal unless told otherwise."""


def default_along(normal: np.ndarray) -> np.ndarray:
    """(3,) a horizontal direction across ``normal`` (for a ceiling, the base's x)."""
    across = np.cross(UP, np.asarray(normal, dtype=float))
    return (
        across / np.linalg.norm(across)
        if np.linalg.norm(across) > 1e-6
        else np.array([1.0, 0.0, 0.0])
    )


def tilted_view(
    point: np.ndarray,
    normal: np.ndarray,
    *,
    distance_mm: float,
    tilt_deg: tuple[float, float] = (0.0, 0.0),
    along: np.ndarray | None = None,
) -> np.ndarray:
    """``T_base_head`` (4, 4) looking at ``point`` (3,) from ``distance_mm``: along
    ``-normal``, then turned about the point by ``tilt_deg`` (about the head's x, then its y),
    so that the head still aims at the point."""
    facing = facing_pose(
        point, normal, default_along(normal) if along is None else along, distance_mm=distance_mm
    )
    R = facing[:3, :3] @ Rotation.from_euler("xy", tilt_deg, degrees=True).as_matrix()
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, np.asarray(point, dtype=float) - distance_mm * R[:, 2]
    return T


def manual_pose(
    point: np.ndarray,
    normal: np.ndarray,
    context: StationContext,
    field: HeadField,
    *,
    tilt_deg: tuple[float, float] = (0.0, 0.0),
    along: np.ndarray | None = None,
    reference_joints_rad: np.ndarray | None = None,
    label: str = "manual pose",
) -> CheckedPose:
    """The checked flange pose that measures ``point`` (3,) base mm, whose surface faces
    ``normal`` (3,), at the working distance and ``tilt_deg``; PoseRejected ("out_of_reach",
    "joint_limits" or "clearance": too close to a wall) naming the pose and what to change."""
    if (
        not np.all(np.isfinite(point))
        or not np.all(np.isfinite(normal))
        or np.linalg.norm(normal) < 1e-9
    ):
        raise ValueError(
            f"{label}: a manual pose needs a finite point and a non-zero normal, "
            f"got {point!r}, {normal!r}"
        )
    T_base_head = tilted_view(
        point, normal, distance_mm=field.working_distance_mm, tilt_deg=tilt_deg, along=along
    )
    return check_pose(
        T_base_head @ np.linalg.inv(context.T_flange_head),
        kinematics=context.kinematics,
        walls=context.walls,
        envelope=context.envelope,
        clearance_mm=context.clearance_mm,
        reference_joints_rad=reference_joints_rad,
        label=f"{label} (tilt {tilt_deg[0]:g}, {tilt_deg[1]:g} deg)",
    )
