"""The data layer's texture stage on a flat panel with a known misalignment: it finds the
slides and the turn in the plane from the texture alone, and leaves the motion off the
plane (which the geometry holds) exactly where the geometric stages put it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from alignment.cloud import Cloud
from alignment.constraint import constraint_of
from alignment.texture_fit import fit_texture

SPOTS = np.random.default_rng(5).uniform([-5, -5, -0.4, 0.4], [95, 45, 0.4, 1.5], (900, 4))
"""(x, y, amplitude, width mm) of the texture's spots."""


def _texture(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    f = np.full_like(x, 0.5)
    for sx, sy, amplitude, width in SPOTS:
        near = (np.abs(x - sx) < 4 * width) & (np.abs(y - sy) < 4 * width)
        f[near] += amplitude * np.exp(-((x[near] - sx) ** 2 + (y[near] - sy) ** 2) / (2 * width**2))
    return np.clip(f, 0.0, 1.0)


def _panel(x0: float, x1: float, seed: int, T: np.ndarray | None = None) -> Cloud:
    """A textured plane z = 0 over [x0, x1] x [0, 40] mm on a 0.15 mm grid (0.005 mm noise), moved
    by ``T``."""
    T = np.eye(4) if T is None else T
    x, y = (v.ravel() for v in np.meshgrid(np.arange(x0, x1, 0.15), np.arange(0.0, 40.0, 0.15)))
    points = np.column_stack([x, y, np.random.default_rng(seed).normal(0.0, 0.005, len(x))])
    normals = np.tile([0.0, 0.0, 1.0], (len(x), 1))
    return Cloud(points @ T[:3, :3].T + T[:3, 3], normals @ T[:3, :3].T, _texture(x, y), 0.15)


@pytest.fixture(scope="module")
def misaligned() -> tuple[Cloud, Cloud, np.ndarray]:
    T_off = np.eye(4)
    T_off[:3, :3] = Rotation.from_euler("z", 0.02, degrees=True).as_matrix()
    T_off[:3, 3] = [0.12, -0.08, 0.05]  # 0.05 mm off the plane too
    return _panel(0.0, 60.0, 1, T_off), _panel(30.0, 90.0, 2), T_off


def _apart_mm(T: np.ndarray, points: np.ndarray) -> tuple[float, float]:
    """(RMS in the plane, RMS off it) mm of ``points`` (n, 3) moved by ``T`` from where they
    were."""
    moved = points @ T[:3, :3].T + T[:3, 3] - points
    return float(np.sqrt(np.mean(np.sum(moved[:, :2] ** 2, axis=1)))), float(
        np.sqrt(np.mean(moved[:, 2] ** 2))
    )


def test_the_texture_settles_the_plane_and_leaves_the_rest(misaligned) -> None:
    source, target, T_off = misaligned
    overlap = source.points[source.points[:, 0] >= 32.0]
    constraint = constraint_of(target.points[::7], target.normals[::7])
    assert constraint.weak.sum() == 3  # a plane: two slides and a turn free
    fit = fit_texture(
        Cloud(
            overlap,
            np.tile([0.0, 0.0, 1.0], (len(overlap), 1)),
            source.feature[source.points[:, 0] >= 32.0],
            0.15,
        ),
        target,
        np.eye(4),
        constraint,
        pixel_mm=0.25,
    )
    truth = np.linalg.inv(T_off)
    in_plane_before, off_before = _apart_mm(truth, overlap)
    in_plane_after, off_after = _apart_mm(truth @ np.linalg.inv(fit.T_target_source), overlap)
    print(
        f"texture stage: in the plane {in_plane_before:.4f} -> {in_plane_after:.4f} mm, off it "
        f"{off_before:.4f} -> {off_after:.4f} mm"
    )
    assert in_plane_before > 0.1 and in_plane_after <= 0.005
    assert off_after == pytest.approx(
        off_before, abs=1e-6
    )  # the texture does not touch what the geometry holds
    assert fit.agreement > 0.95 and fit.agreement > fit.agreement_start and fit.coverage > 0.9


def test_its_information_is_along_the_plane_only(misaligned) -> None:
    source, target, _ = misaligned
    constraint = constraint_of(target.points[::7], target.normals[::7])
    fit = fit_texture(source, target, np.eye(4), constraint, pixel_mm=0.25)
    along_normal = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    along_x, along_y = np.eye(6)[3], np.eye(6)[4]
    held = min(along_x @ fit.information @ along_x, along_y @ fit.information @ along_y)
    assert held > 0 and along_normal @ fit.information @ along_normal < 1e-6 * held


def test_a_texture_that_does_not_match_agrees_poorly(misaligned) -> None:
    source, target, _ = misaligned
    shuffled = Cloud(
        target.points,
        target.normals,
        np.random.default_rng(3).permutation(target.feature),
        target.spacing_mm,
    )
    fit = fit_texture(
        source,
        shuffled,
        np.eye(4),
        constraint_of(target.points[::7], target.normals[::7]),
        pixel_mm=0.25,
    )
    assert fit.agreement < 0.3


def _striped(x0: float, x1: float, seed: int, noise: float = 0.0) -> Cloud:
    """:func:`_panel`'s plane with stripes along y instead (period 3 mm), ``noise`` (sd) added to
    the feature."""
    panel = _panel(x0, x1, seed)
    stripes = 0.5 + 0.3 * np.sin(2 * np.pi * panel.points[:, 0] / 3.0)
    return Cloud(
        panel.points,
        panel.normals,
        stripes + np.random.default_rng(seed).normal(0.0, noise, len(stripes)),
        panel.spacing_mm,
    )


def test_stripes_hold_the_slide_across_them_and_not_along_them() -> None:
    source, target = _striped(0.0, 60.0, 1), _striped(30.0, 90.0, 2)
    fit = fit_texture(
        source,
        target,
        np.eye(4),
        constraint_of(target.points[::7], target.normals[::7]),
        pixel_mm=0.25,
    )
    across, along = np.eye(6)[3], np.eye(6)[4]
    assert across @ fit.information @ across > 0
    assert along @ fit.information @ along < 1e-6 * (across @ fit.information @ across)


def test_a_noisier_feature_holds_less() -> None:
    target = _striped(30.0, 90.0, 2)
    constraint = constraint_of(target.points[::7], target.normals[::7])
    held = [
        fit_texture(
            _striped(0.0, 60.0, 1, noise), target, np.eye(4), constraint, pixel_mm=0.25
        ).information[3, 3]
        for noise in (0.02, 0.08)
    ]
    assert held[1] < 0.25 * held[0]  # the feature's noise 4 times larger: its variance 16 times
