"""What the geometry of an overlap can hold, and keeping ICP to it: a correction keeps its
motion only along the directions the overlap's normals hold, and leaves the others where the
cell put the measurement (docs/decisions/0016).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from alignment import tolerances as tol


@dataclass(frozen=True)
class Constraint:
    """The point-to-plane normal matrix of an overlap about the points' ``centre`` (3,) mm:
    ``strengths`` (6,) its eigenvalues per point, ascending, with ``directions`` (6, 6) as
    columns ((rx, ry, rz) scaled by ``radius_mm``, so that both parts are in the same units,
    then (tx, ty, tz)). A strength is the mean square of the normals' component along a
    direction: 1 for a plane facing it, 0 for a slide along a plane.

    Point-to-plane ICP constrains a motion only where the normals say something: on a plane
    nothing holds the two slides along it and the turn about its normal; along a straight
    moulding nothing holds the slide along the moulding. There ICP wanders with any small
    bias while its residual stays at the points' noise."""

    centre: np.ndarray
    radius_mm: float
    strengths: np.ndarray
    directions: np.ndarray

    @property
    def weak(self) -> np.ndarray:
        """(6,) bool: the directions held less than :data:`tol.WEAK_DIRECTION_STRENGTH`."""
        return self.strengths < tol.WEAK_DIRECTION_STRENGTH


def constraint_of(points: np.ndarray, normals: np.ndarray) -> Constraint:
    """The constraint matched points (n, 3) mm on a surface with ``normals`` (n, 3) put on a
    motion."""
    centre = points.mean(axis=0)
    offsets = points - centre
    radius = float(np.sqrt(np.mean(np.sum(offsets**2, axis=1)))) or 1.0
    jacobian = np.hstack([np.cross(offsets, normals) / radius, normals])
    strengths, directions = np.linalg.eigh(jacobian.T @ jacobian / len(points))
    return Constraint(centre, radius, strengths, directions)


def cross_matrix(v: np.ndarray) -> np.ndarray:
    """(3, 3) the matrix of the cross product ``v x ...`` (``v`` (3,))."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def twist_about(T: np.ndarray, centre: np.ndarray, radius: float = 1.0) -> np.ndarray:
    """(6,) the motion ``T`` (4, 4) about ``centre``: rotation vector times ``radius``, then
    the translation of ``centre``."""
    translation = T[:3, :3] @ centre + T[:3, 3] - centre
    return np.concatenate([Rotation.from_matrix(T[:3, :3]).as_rotvec() * radius, translation])


def motion_about(twist: np.ndarray, centre: np.ndarray, radius: float = 1.0) -> np.ndarray:
    """(4, 4) the motion of :func:`twist_about`'s ``twist`` (6,) about ``centre``."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(twist[:3] / radius).as_matrix()
    T[:3, 3] = twist[3:] + centre - T[:3, :3] @ centre
    return T


def held_to_geometry(
    T_start: np.ndarray, T_result: np.ndarray, constraint: Constraint
) -> np.ndarray:
    """``T_result`` (4, 4) with its motion from ``T_start`` kept only along the directions the
    geometry holds (``constraint`` taken at the result, in the target's frame); along the
    others it stays where it started (the arm is good to tenths of a millimetre), for the data
    layer or the pose graph to settle."""
    if not constraint.weak.any():
        return T_result
    step = T_result @ np.linalg.inv(T_start)
    strong = constraint.directions[:, ~constraint.weak]
    kept = strong @ (strong.T @ twist_about(step, constraint.centre, constraint.radius_mm))
    return motion_about(kept, constraint.centre, constraint.radius_mm) @ T_start


def held_information(constraint: Constraint, sigma_mm: float) -> np.ndarray:
    """(6, 6) what the overlap says about the motion (twist (rx, ry, rz, tx, ty, tz) about
    the frame's origin, per mm² and rad²): the point-to-plane normal matrix per matched
    point, with nothing along the weak directions (a held ICP did not estimate them), as if
    the overlap as a whole placed the two measurements to ``sigma_mm`` along a motion it holds
    fully (a plane facing it). Its errors are those of the two measurements' shapes, common
    to all the matched points, so their number does not make it any surer."""
    strong = ~constraint.weak
    about_centre = (
        constraint.directions[:, strong] * constraint.strengths[strong]
    ) @ constraint.directions[:, strong].T
    to_centre = np.zeros((6, 6))
    to_centre[:3, :3] = constraint.radius_mm * np.eye(3)
    to_centre[3:, 3:] = np.eye(3)
    to_centre[3:, :3] = -cross_matrix(constraint.centre)
    return to_centre.T @ about_centre @ to_centre / sigma_mm**2


def placement_information(points: np.ndarray, axes: np.ndarray, sigma_mm: float) -> np.ndarray:
    """(6, 6) about the frame's origin (twist (rx, ry, rz, tx, ty, tz)): every one of
    ``points`` (n, 3) mm placed to ``sigma_mm`` along each of ``axes`` (k, 3) unit, as one
    overlap (the mean over the points, not their sum)."""
    information = np.zeros((6, 6))
    for axis in axes:
        jacobian = np.hstack([np.cross(points, axis), np.broadcast_to(axis, points.shape)])
        information += jacobian.T @ jacobian
    return information / (len(points) * sigma_mm**2)
