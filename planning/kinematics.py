"""Forward and inverse kinematics of six-axis arms in standard Denavit-Hartenberg form.

Frame 0 is the robot ``base``, frame 6 the ``flange``; lengths mm, angles rad. The inverse is
closed-form and needs UR's geometry (:meth:`ArmKinematics.inverse`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


def _six_floats(name: str, values: tuple[float, ...]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if len(out) != 6 or not np.all(np.isfinite(out)):
        raise ValueError(f"{name} needs 6 finite values, got {values!r}")
    return out


@dataclass(frozen=True)
class DHParameters:
    """Standard DH parameters of a six-axis arm; each field is a tuple of 6 floats.

    Joint ``i`` contributes ``T_{i-1}_i = Rz(q_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
    the convention Universal Robots publishes.
    """

    a_mm: tuple[float, ...]
    d_mm: tuple[float, ...]
    alpha_rad: tuple[float, ...]
    theta_offset_rad: tuple[float, ...] = (0.0,) * 6

    def __post_init__(self) -> None:
        for name in ("a_mm", "d_mm", "alpha_rad", "theta_offset_rad"):
            object.__setattr__(self, name, _six_floats(name, getattr(self, name)))


UR10E_DH = DHParameters(
    a_mm=(0.0, -612.7, -571.55, 0.0, 0.0, 0.0),
    d_mm=(180.7, 0.0, 0.0, 174.15, 119.85, 116.55),
    alpha_rad=(np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0),
)
"""UR10e nominal DH parameters as published by Universal Robots."""


@dataclass(frozen=True)
class JointLimits:
    """Inclusive joint ranges (rad), tuples of 6 floats."""

    lower_rad: tuple[float, ...]
    upper_rad: tuple[float, ...]

    def __post_init__(self) -> None:
        lower = _six_floats("lower_rad", self.lower_rad)
        upper = _six_floats("upper_rad", self.upper_rad)
        if any(lo > hi for lo, hi in zip(lower, upper, strict=True)):
            raise ValueError(f"joint limits: lower {lower} exceeds upper {upper}")
        object.__setattr__(self, "lower_rad", lower)
        object.__setattr__(self, "upper_rad", upper)

    def contains(self, joints_rad: np.ndarray, *, tol_rad: float = 1e-12) -> bool:
        """Whether joints (6,) rad lie inside the limits (with ``tol_rad`` of slack)."""
        q = np.asarray(joints_rad, dtype=float)
        return bool(
            np.all(q >= np.subtract(self.lower_rad, tol_rad))
            and np.all(q <= np.add(self.upper_rad, tol_rad))
        )


_TWO_PI = 2.0 * np.pi
UR10E_LIMITS = JointLimits(
    lower_rad=(-_TWO_PI, -_TWO_PI, -np.pi, -_TWO_PI, -_TWO_PI, -_TWO_PI),
    upper_rad=(_TWO_PI, _TWO_PI, np.pi, _TWO_PI, _TWO_PI, _TWO_PI),
)
"""UR10e joint ranges: +-2 pi on every joint except the elbow (+-pi)."""


def dh_matrix(*, a_mm: float, d_mm: float, alpha_rad: float, theta_rad: float) -> np.ndarray:
    """One DH step ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``, (4, 4) float64."""
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, a_mm * ct],
            [st, ct * ca, -ct * sa, a_mm * st],
            [0.0, sa, ca, d_mm],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def joint_frames(dh: DHParameters, joints_rad: np.ndarray) -> np.ndarray:
    """``T_base_i`` for i = 0..6, (7, 4, 4) float64 (index 0 is the identity)."""
    q = np.asarray(joints_rad, dtype=float)
    if q.shape != (6,):
        raise ValueError(f"joints_rad must have shape (6,), got {q.shape}")
    frames = np.empty((7, 4, 4))
    frames[0] = np.eye(4)
    for i in range(6):
        step = dh_matrix(
            a_mm=dh.a_mm[i],
            d_mm=dh.d_mm[i],
            alpha_rad=dh.alpha_rad[i],
            theta_rad=q[i] + dh.theta_offset_rad[i],
        )
        frames[i + 1] = frames[i] @ step
    return frames


def forward(dh: DHParameters, joints_rad: np.ndarray) -> np.ndarray:
    """``T_base_flange`` (4, 4) float64, mm, of any DH model at joints (6,) rad (the virtual
    arm's perturbed model uses it)."""
    return joint_frames(dh, joints_rad)[6]


def forward_many(dh: DHParameters, joints_rad: np.ndarray) -> np.ndarray:
    """``T_base_flange`` (n, 4, 4) float64, mm, at joint sets (n, 6) rad (vectorised)."""
    q = np.asarray(joints_rad, dtype=float)
    if q.ndim != 2 or q.shape[1] != 6:
        raise ValueError(f"joints_rad must have shape (n, 6), got {q.shape}")
    T = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
    for i in range(6):
        theta = q[:, i] + dh.theta_offset_rad[i]
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(dh.alpha_rad[i]), np.sin(dh.alpha_rad[i])
        step = np.zeros((len(q), 4, 4))
        step[:, 0] = np.stack([ct, -st * ca, st * sa, dh.a_mm[i] * ct], axis=1)
        step[:, 1] = np.stack([st, ct * ca, -ct * sa, dh.a_mm[i] * st], axis=1)
        step[:, 2] = (0.0, sa, ca, dh.d_mm[i])
        step[:, 3, 3] = 1.0
        T = T @ step
    return T


class ArmKinematics:
    """Kinematics of one arm: a DH model and its joint limits."""

    def __init__(self, dh: DHParameters, limits: JointLimits) -> None:
        self.dh = dh
        self.limits = limits

    def __repr__(self) -> str:
        return f"ArmKinematics(dh={self.dh!r}, limits={self.limits!r})"

    def forward(self, joints_rad: np.ndarray) -> np.ndarray:
        """``T_base_flange`` (4, 4) float64, mm, at joints (6,) rad."""
        return forward(self.dh, joints_rad)

    def link_origins(self, joints_rad: np.ndarray) -> np.ndarray:
        """Base origin and the origins of DH frames 1..6 in the base frame, (7, 3) mm.

        The segments between consecutive origins run along the arm (for UR's DH model they
        lie on the joint axes, not on the link shells' surface), so clearance checks add a
        margin for the links' radius.
        """
        return joint_frames(self.dh, joints_rad)[:, :3, 3].copy()

    def principal_inverse(self, T_base_flange: np.ndarray) -> np.ndarray:
        """Closed-form solutions (k, 6) rad, k <= 8, each joint in (-pi, pi], no limits.

        The closed form holds for UR's geometry only (three parallel middle axes,
        spherical-free offset wrist), derived as in Hawkins, "Analytic inverse kinematics for
        the Universal Robots UR-5/UR-10 arms" (2013); other geometries raise ValueError.
        """
        T = np.asarray(T_base_flange, dtype=float)
        if T.shape != (4, 4):
            raise ValueError(f"T_base_flange must have shape (4, 4), got {T.shape}")
        solutions = _ur_solutions(self.dh, T)
        return _wrap_to_pi(solutions - np.asarray(self.dh.theta_offset_rad))

    def inverse(self, T_base_flange: np.ndarray) -> np.ndarray:
        """All solutions (k, 6) rad reaching ``T_base_flange``, 2 pi wraps included.

        Each closed-form solution is expanded by +-2 pi on every joint and only combinations
        inside the joint limits are kept; k = 0 (shape (0, 6)) when the pose is unreachable.
        """
        return self.wrapped(self.principal_inverse(T_base_flange))

    def wrapped(self, principal: np.ndarray) -> np.ndarray:
        """(k, 6) every 2 pi wrap inside the joint limits of the solutions ``principal`` (m, 6)."""
        rows = [row for q in principal for row in self._wraps(q)]
        return np.array(rows, dtype=float).reshape(-1, 6)

    def nearest_inverse(
        self, T_base_flange: np.ndarray, *, reference_joints_rad: np.ndarray
    ) -> np.ndarray | None:
        """The solution (6,) rad closest (Euclidean, in joint space) to the reference, or None."""
        solutions = self.inverse(T_base_flange)
        if len(solutions) == 0:
            return None
        ref = np.asarray(reference_joints_rad, dtype=float).reshape(6)
        return solutions[np.argmin(np.sum((solutions - ref) ** 2, axis=1))].copy()

    def _wraps(self, q: np.ndarray) -> list[tuple[float, ...]]:
        options = []
        for i, qi in enumerate(q):
            cands = (qi - _TWO_PI, qi, qi + _TWO_PI)
            lo, hi = self.limits.lower_rad[i] - 1e-12, self.limits.upper_rad[i] + 1e-12
            options.append([c for c in cands if lo <= c <= hi])
        return list(itertools.product(*options))


def _wrap_to_pi(angles: np.ndarray) -> np.ndarray:
    """Angles mapped to (-pi, pi], same shape; the input is not modified."""
    wrapped = np.mod(angles + np.pi, _TWO_PI) - np.pi
    return np.where(wrapped <= -np.pi, wrapped + _TWO_PI, wrapped)


# --- closed-form inverse for UR geometry (angles below are DH angles, offsets included) ---

_UR_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
_ACOS_SLACK = 1e-10  # |cos| up to 1 + slack is treated as 1 (rounding at the reach boundary)


def _check_ur_geometry(dh: DHParameters) -> None:
    zeros = (dh.a_mm[0], dh.a_mm[3], dh.a_mm[4], dh.a_mm[5], dh.d_mm[1], dh.d_mm[2])
    if not (np.allclose(dh.alpha_rad, _UR_ALPHA, atol=1e-12) and np.allclose(zeros, 0.0)):
        raise ValueError(
            "closed-form inverse kinematics needs UR's nominal geometry (a1=a4=a5=a6=0, "
            "d2=d3=0, alpha=(pi/2,0,0,pi/2,-pi/2,0)); use the nominal model for planning"
        )


def _step(dh: DHParameters, i: int, theta_rad: float) -> np.ndarray:
    return dh_matrix(
        a_mm=dh.a_mm[i], d_mm=dh.d_mm[i], alpha_rad=dh.alpha_rad[i], theta_rad=theta_rad
    )


def _safe_acos(c: float) -> list[float]:
    """Both solutions +-acos(c), [] when |c| > 1 beyond rounding."""
    if abs(c) > 1.0 + _ACOS_SLACK:
        return []
    angle = float(np.arccos(np.clip(c, -1.0, 1.0)))
    return [angle, -angle]


def _shoulder_pan(dh: DHParameters, T: np.ndarray) -> list[float]:
    """q1: the wrist centre's offset along joint 2's axis (s1, -c1, 0) must equal d4."""
    p05 = T[:3, 3] - dh.d_mm[5] * T[:3, 2]
    r = float(np.hypot(p05[0], p05[1]))
    if r < abs(dh.d_mm[3]) * (1.0 + _ACOS_SLACK) or r == 0.0:
        return []
    psi, delta = float(np.arctan2(p05[1], p05[0])), float(np.arcsin(dh.d_mm[3] / r))
    return [psi + delta, psi + np.pi - delta]


def _wrist2(dh: DHParameters, T: np.ndarray, q1: float) -> list[float]:
    """q5 from the flange's offset along joint 2's axis: d4 + d6 cos q5."""
    offset = T[0, 3] * np.sin(q1) - T[1, 3] * np.cos(q1)
    return _safe_acos((offset - dh.d_mm[3]) / dh.d_mm[5])


def _wrist3(T: np.ndarray, q1: float, q5: float) -> float:
    """q6 from joint 2's axis seen in the flange frame: (c6 s5, -s6 s5, c5)."""
    s5 = np.sin(q5)
    if abs(s5) < 1e-12:
        return 0.0  # wrist singularity: any q6 works, q2..q4 absorb it
    v = T[:3, :3].T @ np.array([np.sin(q1), -np.cos(q1), 0.0])
    return float(np.arctan2(-v[1] / s5, v[0] / s5))


def _planar(
    dh: DHParameters, T: np.ndarray, q156: tuple[float, float, float]
) -> list[tuple[float, float, float]]:
    """(q2, q3, q4) of the planar 3R chain between frames 1 and 4."""
    q1, q5, q6 = q156
    T14 = np.linalg.inv(_step(dh, 0, q1)) @ T @ np.linalg.inv(_step(dh, 4, q5) @ _step(dh, 5, q6))
    x, y = T14[0, 3], T14[1, 3]
    a2, a3 = dh.a_mm[1], dh.a_mm[2]
    out = []
    for q3 in _safe_acos((x * x + y * y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)):
        q2 = np.arctan2(y, x) - np.arctan2(a3 * np.sin(q3), a2 + a3 * np.cos(q3))
        q4 = np.arctan2(T14[1, 0], T14[0, 0]) - q2 - q3
        out.append((float(q2), q3, float(q4)))
    return out


def _ur_solutions(dh: DHParameters, T: np.ndarray) -> np.ndarray:
    """Up to 8 DH-angle solutions (k, 6) of UR's closed-form inverse (before wrapping)."""
    _check_ur_geometry(dh)
    rows = []
    for q1 in _shoulder_pan(dh, T):
        for q5 in _wrist2(dh, T, q1):
            q6 = _wrist3(T, q1, q5)
            rows += [(q1, q2, q3, q4, q5, q6) for q2, q3, q4 in _planar(dh, T, (q1, q5, q6))]
    return _unique_rows(np.array(rows, dtype=float).reshape(-1, 6))


def _unique_rows(q: np.ndarray) -> np.ndarray:
    """Rows with duplicates (equal modulo 2 pi within 1e-9 rad) removed, order kept."""
    keep: list[np.ndarray] = []
    for row in q:
        if not any(np.all(np.abs(_wrap_to_pi(row - k)) < 1e-9) for k in keep):
            keep.append(row)
    return np.array(keep, dtype=float).reshape(-1, 6)
