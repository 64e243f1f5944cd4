"""Solving the hand-eye transform ``T_flange_head`` (eye-in-hand, board fixed) from robot poses and
board views: OpenCV's closed-form methods cross-checked, then refined by least squares. Millimetres.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from cell.calibrate.hand_eye.board import (
    HandEyeView,
    HeadOptics,
    board_corners_mm,
    board_poses,
    perturbed,
    view_residuals,
)
from cell.calibrate.hand_eye.motion import DEFAULT_LIMITS, HandEyeError, HandEyeLimits, check_motion

logger = logging.getLogger("scancell.cell")
METHODS = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
"""OpenCV's closed-form hand-eye methods, cross-checked on every calibration."""


@dataclass(frozen=True)
class HandEyeSolution:
    """``T_flange_head`` and ``T_base_board`` (4, 4) mm; ``report``: residuals and checks
    (JSON-ready)."""

    T_flange_head: np.ndarray
    T_base_board: np.ndarray
    report: dict


def difference(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(translation mm, rotation deg) between two (4, 4) transforms."""
    delta = np.linalg.inv(T_a) @ T_b
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(
        np.degrees(Rotation.from_matrix(delta[:3, :3]).magnitude())
    )


def closed_form(
    T_base_flanges: Sequence[np.ndarray], T_head_boards: Sequence[np.ndarray]
) -> dict[str, np.ndarray]:
    """``T_flange_head`` (4, 4) by each of :data:`METHODS` (gripper = flange, camera = head);
    a method whose rotation is not a rotation (inconsistent input) is left out."""
    results = {}
    for name, method in METHODS.items():
        R, t = cv2.calibrateHandEye(
            [T[:3, :3] for T in T_base_flanges],
            [T[:3, 3] for T in T_base_flanges],
            [T[:3, :3] for T in T_head_boards],
            [T[:3, 3] for T in T_head_boards],
            method=method,
        )
        R = np.asarray(R, dtype=np.float64)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, t.ravel()
        if (
            np.all(np.isfinite(X))
            and np.allclose(R @ R.T, np.eye(3), atol=1e-6)
            and np.linalg.det(R) > 0
        ):
            results[name] = X
    return results


def consensus(results: dict[str, np.ndarray], limits: HandEyeLimits) -> tuple[str, list[str]]:
    """The method closest to all others and the methods that agree with it; HandEyeError if
    fewer than ``limits.min_agreeing_methods`` do."""
    names = list(results)
    if len(names) < limits.min_agreeing_methods:
        raise HandEyeError(
            f"only {len(names)} of the {len(METHODS)} closed-form hand-eye methods gave a rotation "
            f"at all: the poses "
            "and the board views are inconsistent (are the poses T_base_flange, not inverted?)"
        )

    def cost(a: str) -> float:
        return sum(
            d_mm / limits.methods_agree_mm + d_deg / limits.methods_agree_deg
            for d_mm, d_deg in (difference(results[a], results[b]) for b in names)
        )

    centre = min(names, key=cost)
    agreeing = [
        n
        for n in names
        if all(
            d <= tol
            for d, tol in zip(
                difference(results[centre], results[n]),
                (limits.methods_agree_mm, limits.methods_agree_deg),
                strict=True,
            )
        )
    ]
    if len(agreeing) < limits.min_agreeing_methods:
        spread = {n: [round(v, 2) for v in difference(results[centre], results[n])] for n in names}
        raise HandEyeError(
            f"the closed-form hand-eye methods disagree (mm, deg from {centre}: {spread}); only "
            f"{len(agreeing)} "
            f"agree within {limits.methods_agree_mm:g} mm and {limits.methods_agree_deg:g} deg. "
            f"The poses or the "
            "board detections are inconsistent: check the board did not move and the poses are "
            "T_base_flange"
        )
    return centre, agreeing


def board_centres(
    T_base_flanges: Sequence[np.ndarray],
    T_head_boards: Sequence[np.ndarray],
    T_flange_head: np.ndarray,
    centre_in_board: np.ndarray,
) -> np.ndarray:
    """(n, 3) the board's centre in the base frame as each view puts it."""
    point = np.append(centre_in_board, 1.0)
    return np.stack(
        [
            (A @ T_flange_head @ B @ point)[:3]
            for A, B in zip(T_base_flanges, T_head_boards, strict=True)
        ]
    )


def mean_pose(poses: Sequence[np.ndarray]) -> np.ndarray:
    """(4, 4) the chordal mean rotation and mean translation of ``poses``."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_matrix(np.stack([P[:3, :3] for P in poses])).mean().as_matrix()
    T[:3, 3] = np.mean([P[:3, 3] for P in poses], axis=0)
    return T


@dataclass(frozen=True)
class ArmAccuracy:
    """What the refinement assumes of the arm's reported poses: independent errors of this
    size (1 sigma per axis) in the flange frame, and of the board corners' detection. The
    arm's absolute error (tenths of a millimetre) is far larger than what the images resolve
    (0.1 px is 0.01 mm on the wall), so each view's reported pose is refined too, held to it by
    this prior: otherwise the arm's translation errors leak into the head's rotation."""

    position_mm: float = 0.3
    rotation_deg: float = 0.01
    corner_px: float = 0.1


STEPS = np.array([1e-6] * 3 + [1e-4] * 3)
"""Finite-difference steps of a pose parameter: rotation vector rad, translation mm."""


def _jacobian(
    residuals: Callable[[np.ndarray], np.ndarray], x: np.ndarray, row_view: np.ndarray
) -> np.ndarray:
    """Dense forward-difference Jacobian of ``residuals`` at x (12 shared parameters, then 6 per
    view) in 18 evaluations: a view's residuals (``row_view``: the view of each residual row)
    depend on its own 6 parameters only, so each of those is stepped in every view at once."""
    base = residuals(x)
    J = np.zeros((len(base), len(x)))
    for column in range(12):
        step = np.zeros_like(x)
        step[column] = STEPS[column % 6]
        J[:, column] = (residuals(x + step) - base) / STEPS[column % 6]
    rows = np.arange(len(base))
    for k in range(6):
        step = np.zeros_like(x)
        step[12 + k :: 6] = STEPS[k]
        J[rows, 12 + 6 * row_view + k] = (residuals(x + step) - base) / STEPS[k]
    return J


def refine(
    views: Sequence[HandEyeView],
    optics: HeadOptics,
    board: cv2.aruco.CharucoBoard,
    X0: np.ndarray,
    B0: np.ndarray,
    min_corners: int,
    arm: ArmAccuracy,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``T_flange_head``, ``T_base_board`` minimising the reprojection error of every view (each
    view's reported flange pose corrected within ``arm``'s accuracy); the final reprojection
    residuals (2m,) px and the flange corrections (n, 6) (rotation vector rad, translation mm)."""
    prior = np.array([np.radians(arm.rotation_deg)] * 3 + [arm.position_mm] * 3)
    corner_points = board_corners_mm(board)

    def reprojections(step: np.ndarray) -> list[np.ndarray]:
        X_inv, B = np.linalg.inv(perturbed(X0, step[:6])), perturbed(B0, step[6:12])
        return [
            view_residuals(
                X_inv
                @ np.linalg.inv(perturbed(v.T_base_flange, step[12 + 6 * i : 18 + 6 * i]))
                @ B,
                v,
                optics,
                corner_points,
                min_corners,
            )
            for i, v in enumerate(views)
        ]

    def residuals(step: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [
                *(r / arm.corner_px for r in reprojections(step)),
                step[12:] / np.tile(prior, len(views)),
            ]
        )

    x0 = np.zeros(12 + 6 * len(views))
    counts = [len(r) for r in reprojections(x0)] + [6] * len(views)
    row_view = np.repeat(np.concatenate([np.arange(len(views))] * 2), counts)
    fit = least_squares(
        residuals,
        x0,
        jac=lambda x: _jacobian(residuals, x, row_view),
        method="lm",
        x_scale=np.tile([1e-3] * 3 + [0.1] * 3, 2 + len(views)),
    )
    return (
        perturbed(X0, fit.x[:6]),
        perturbed(B0, fit.x[6:12]),
        np.concatenate(reprojections(fit.x)),
        fit.x[12:].reshape(-1, 6),
    )


def _rms(vectors: np.ndarray) -> float:
    """RMS length of the rows of ``vectors`` (n, d)."""
    return float(np.sqrt(np.mean(np.sum(vectors**2, axis=1))))


def _method_differences(
    X: np.ndarray, methods: dict[str, np.ndarray]
) -> dict[str, dict[str, float]]:
    """Each closed-form method's distance (mm, deg) from the refined ``X``."""
    return {
        name: dict(
            zip(
                ("from_refined_mm", "from_refined_deg"),
                (round(v, 4) for v in difference(X, T)),
                strict=True,
            )
        )
        for name, T in methods.items()
    }


def solve_hand_eye(
    views: Sequence[HandEyeView],
    optics: HeadOptics,
    board: cv2.aruco.CharucoBoard,
    limits: HandEyeLimits = DEFAULT_LIMITS,
    arm: ArmAccuracy = ArmAccuracy(),
) -> HandEyeSolution:
    """``T_flange_head`` from ``views`` of a fixed ``board``; HandEyeError (naming the problem)
    for a pose set that cannot determine it or data that do not fit one rigid set-up.

    For every view i, ``T_base_board = T_base_flange_i @ T_flange_head @ T_head_board_i``. The
    closed-form :data:`METHODS` (each named with ``method=``: docs/library-traps.md "OpenCV
    (4.14)") are cross-checked against each other; then ``T_flange_head`` and ``T_base_board``
    are refined together over the reprojection error of every corner in both cameras, the head
    calibration held fixed and each reported flange pose corrected within the arm's accuracy
    (docs/decisions/0013)."""
    kept, T_head_boards = board_poses(views, optics, board, min_corners=limits.min_corners)
    T_base_flanges = [v.T_base_flange for v in kept]
    spans = check_motion(T_base_flanges, T_head_boards, limits)
    methods = closed_form(T_base_flanges, T_head_boards)
    centre, agreeing = consensus(methods, limits)
    X0 = methods[centre]
    B0 = mean_pose([A @ X0 @ B for A, B in zip(T_base_flanges, T_head_boards, strict=True)])
    X, B, residuals, corrections = refine(kept, optics, board, X0, B0, limits.min_corners, arm)
    corners = board_corners_mm(board)
    centres = board_centres(
        T_base_flanges, T_head_boards, X, (corners.min(axis=0) + corners.max(axis=0)) / 2
    )
    spread = _rms(centres - centres.mean(axis=0))
    report = {
        "poses": len(kept),
        "poses_without_board": len(views) - len(kept),
        "reprojection_rms_px": round(_rms(residuals.reshape(-1, 2)), 4),
        "board_spread_mm": round(spread, 4),
        "arm_correction_rms_mm": round(_rms(corrections[:, 3:]), 4),
        "arm_correction_rms_deg": round(float(np.degrees(_rms(corrections[:, :3]))), 5),
        "rotation_spans_deg": [round(float(s), 1) for s in spans],
        "methods": _method_differences(X, methods),
        "methods_agreeing": agreeing,
        "initial_method": centre,
    }
    logger.info(
        "hand-eye: %d poses, reprojection RMS %.3f px, board spread %.3f mm",
        len(kept),
        report["reprojection_rms_px"],
        spread,
    )
    if spread > limits.max_board_spread_mm:
        raise HandEyeError(
            f"the views do not fit one rigid set-up: the board's centre in the base frame spreads "
            f"{spread:.2f} mm "
            f"(RMS over the views; limit {limits.max_board_spread_mm:g} mm). The board moved, the "
            f"head is loose "
            "on the flange, or the poses are not the reported T_base_flange (inverted?)"
        )
    return HandEyeSolution(X, B, report)
