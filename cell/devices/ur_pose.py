"""Conversions between the project's ``T_base_flange`` (4, 4) mm and ur-rtde's pose vectors, at the
real UR driver's edge. Mixed units fail silently, so both directions refuse values no UR arm can
have.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

MAX_UR_REACH_M = 5.0
"""No UR arm reaches farther than this from its base (UR20/UR30: about 1.75 m)."""
MIN_FLANGE_DISTANCE_MM = 5.0
"""The flange of a real arm is never this close to the base origin (it is inside the base)."""


def T_from_ur_pose(pose: Sequence[float]) -> np.ndarray:
    """``T_base_flange`` (4, 4) float64, mm, from a UR pose ``[x, y, z, rx, ry, rz]``: position
    in metres and a rotation vector (axis times angle, radians), in the robot base frame.

    Raises ValueError for a pose that is not 6 finite numbers or whose position is farther
    than 5 m from the base (a pose in millimetres passed where metres belong).
    """
    p = np.array(pose, dtype=float)
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise ValueError(f"a UR pose is 6 finite numbers [x, y, z, rx, ry, rz], got {pose!r}")
    _check_metres(p[:3])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(p[3:]).as_matrix()
    T[:3, 3] = p[:3] * 1000.0
    return T


def ur_pose_from_T(T_base_flange: np.ndarray) -> list[float]:
    """UR pose ``[x, y, z, rx, ry, rz]`` (m, rotation vector rad) from ``T_base_flange`` (mm).

    Raises ValueError for a matrix that is not a rigid transform, or whose position looks
    like metres (flange closer than 5 mm to the base but not at it) or is beyond 5 m.
    """
    T = np.asarray(T_base_flange, dtype=float)
    _check_rigid(T)
    _check_millimetres(T[:3, 3])
    rotvec = Rotation.from_matrix(T[:3, :3]).as_rotvec()
    return [float(v) for v in (*(T[:3, 3] / 1000.0), *rotvec)]


def _check_metres(position_m: np.ndarray) -> None:
    distance_m = float(np.linalg.norm(position_m))
    if distance_m > MAX_UR_REACH_M:
        raise ValueError(
            f"UR pose position is {distance_m:.1f} m from the base, beyond any UR arm's reach: "
            "it looks like millimetres; ur-rtde poses are in metres (divide x, y, z by 1000)"
        )


def _check_millimetres(position_mm: np.ndarray) -> None:
    distance_mm = float(np.linalg.norm(position_mm))
    if 0.0 < distance_mm < MIN_FLANGE_DISTANCE_MM:
        raise ValueError(
            f"T_base_flange puts the flange {distance_mm:.3f} mm from the base: it looks like "
            "metres; the project's transforms are in millimetres (multiply by 1000)"
        )
    if distance_mm > MAX_UR_REACH_M * 1000.0:
        raise ValueError(
            f"T_base_flange puts the flange {distance_mm / 1000:.1f} m from the base, beyond "
            "any UR arm's reach: check its units (millimetres expected)"
        )


def _check_rigid(T: np.ndarray) -> None:
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_base_flange must be a finite (4, 4) array, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError("T_base_flange's rotation block is not a rotation (orthonormal, det 1)")
    if not np.allclose(T[3], (0.0, 0.0, 0.0, 1.0)):
        raise ValueError(f"T_base_flange's last row must be [0, 0, 0, 1], got {T[3]}")
