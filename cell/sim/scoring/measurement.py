"""Scoring what the cell believes against the virtual truth (reports and tests only)."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from alignment.constraint import motion_about
from cell.sim.truth import SimTruth

if TYPE_CHECKING:
    from cell.sim.room.surfaces import Surface
    from cell.site.model import Site
    from headdriver.scan import Scan


class TransformError(NamedTuple):
    """How far one transform lies from another."""

    translation_mm: float
    rotation_deg: float


def transform_error(T_estimate: np.ndarray, T_true: np.ndarray) -> TransformError:
    """(translation mm, rotation deg) between two (4, 4) transforms."""
    delta = np.linalg.inv(T_true) @ np.asarray(T_estimate)
    return TransformError(
        float(np.linalg.norm(T_true[:3, 3] - np.asarray(T_estimate)[:3, 3])),
        float(np.degrees(Rotation.from_matrix(delta[:3, :3]).magnitude())),
    )


def pose_chain_report(truth: SimTruth, pose_record: dict) -> dict[str, float]:
    """How far each link of a capture's believed pose chain is from the truth, now."""
    arm_mm, arm_deg = transform_error(
        np.array(pose_record["T_base_flange_reported"]), truth.T_base_flange()
    )
    platform_mm, platform_deg = transform_error(
        np.array(pose_record["platform"]["T_room_platform"]), truth.T_room_platform()
    )
    head_mm, head_deg = transform_error(
        np.array(pose_record["T_room_head"]), truth.rig_pose().T_room_head
    )
    lift_true = truth.T_platform_base()[2, 3]
    return {
        "arm_flange_error_mm": round(arm_mm, 4),
        "arm_flange_error_deg": round(arm_deg, 5),
        "platform_error_mm": round(platform_mm, 2),
        "platform_error_deg": round(platform_deg, 3),
        "lift_height_error_mm": round(abs(lift_true - pose_record["lift_height_mm"]), 3),
        "hand_eye_error_mm": round(
            transform_error(
                np.array(pose_record["T_flange_head"]), truth.head.T_flange_head
            ).translation_mm,
            3,
        ),
        "hand_eye_error_deg": round(
            transform_error(
                np.array(pose_record["T_flange_head"]), truth.head.T_flange_head
            ).rotation_deg,
            4,
        ),
        "head_in_room_error_mm": round(head_mm, 2),
        "head_in_room_error_deg": round(head_deg, 3),
    }


FIT_SAMPLE = 200_000
FIT_INLIER_MM = 0.2


def surface_rows(
    surface: Surface, points: np.ndarray, T_room_frame: np.ndarray, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton rows (m, 6) and misfits (m,) of ``points`` (n, 3), in a frame that
    ``T_room_frame`` (4, 4) puts in the room, against ``surface``: how their distance to it
    changes with a small motion of that frame (rotation vector, then translation, mm) about
    ``centre`` (3,, that frame), for the points within FIT_INLIER_MM of it."""
    room = points @ T_room_frame[:3, :3].T + T_room_frame[:3, 3]
    d = surface.surface_distance(room)
    grad = (
        np.stack(
            [(surface.surface_distance(room + 0.01 * e) - d) / 0.01 for e in np.eye(3)], axis=1
        )
        @ T_room_frame[:3, :3]
    )
    near = np.abs(d) < FIT_INLIER_MM
    return np.concatenate([np.cross(points - centre, grad), grad], axis=1)[near], -d[near]


def rigid_fit_to_surface(
    surface: Surface, points_room: np.ndarray, iterations: int = 4
) -> np.ndarray:
    """T (4, 4), room frame: the small rigid motion that best puts ``points_room`` (n, 3) on
    ``surface`` (Gauss-Newton on point-to-surface distance, points within FIT_INLIER_MM). It
    takes out the head-frame datum of an estimated calibration (which hand-eye calibration
    absorbs), never noise or shape errors."""
    rng = np.random.default_rng(0)
    q = points_room[
        rng.choice(len(points_room), min(len(points_room), FIT_SAMPLE), replace=False)
    ].astype(np.float64)
    centre, T = q.mean(axis=0), np.eye(4)
    for _ in range(iterations):
        rows, misfit = surface_rows(surface, q @ T[:3, :3].T + T[:3, 3], np.eye(4), centre)
        T = motion_about(np.linalg.lstsq(rows, misfit, rcond=None)[0], centre) @ T
    return T


def _distance_figures(distance: np.ndarray, suffix: str = "") -> dict[str, float]:
    return {
        f"relief_rms{suffix}_mm": round(float(np.sqrt(np.mean(distance**2))), 5),
        f"relief_mean{suffix}_mm": round(float(np.mean(distance)), 5),
        f"outlier_fraction{suffix}": float(np.mean(np.abs(distance) > 0.2)),
    }


def relief_report(truth: SimTruth, scan: Scan, section: str) -> dict[str, float]:
    """Decoded points (head frame, taken at the head's current pose) against the section's
    true relief: RMS distance, mean (bias) and the fraction beyond 0.2 mm, as they are and
    (``_fitted``) after :func:`rigid_fit_to_surface`, with the size of that fit."""
    T = truth.rig_pose().T_room_head
    room = scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    surface = truth.room.sections[section]
    fit = rigid_fit_to_surface(surface, room)
    fitted = room @ fit[:3, :3].T + fit[:3, 3]
    shift_mm = float(np.linalg.norm(fitted.mean(axis=0) - room.mean(axis=0)))
    return {
        **_distance_figures(surface.surface_distance(room)),
        **_distance_figures(surface.surface_distance(fitted), "_fitted"),
        "fit_shift_mm": round(shift_mm, 4),
        "fit_rotation_deg": round(
            float(np.degrees(Rotation.from_matrix(fit[:3, :3]).magnitude())), 5
        ),
    }


def true_head_clearance_mm(truth: SimTruth, site: Site) -> float:
    """The head's true clearance now: the least distance of its envelope (where the arm
    really holds it, the platform where it really stands) beyond any wall's or ceiling's
    relief envelope, mm."""
    from cell.pose.chain import walls_in_base
    from planning.safety import HeadEnvelope

    T_room_flange = truth.rig_pose().T_room_base @ truth.T_base_flange()
    corners = HeadEnvelope.box().points_flange_mm @ T_room_flange[:3, :3].T + T_room_flange[:3, 3]
    return min(
        float(w.distance_mm(corners).min() - w.relief_envelope_mm)
        for w in walls_in_base(site, np.eye(4))
    )
