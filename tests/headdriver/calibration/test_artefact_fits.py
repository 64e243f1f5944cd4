"""Sphere and plane fits recover known artefacts from noisy points with outliers."""

from __future__ import annotations

import numpy as np

from headdriver.calibration.artefact_fits import find_plane, find_spheres, fit_sphere, trimmed_range


def _cap(centre, radius, n, noise, rng):
    """Points on the half of a sphere facing -z (what a scanner sees), with noise."""
    direction = rng.normal(size=(n, 3))
    direction[:, 2] = -np.abs(direction[:, 2])
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    return centre + (radius + noise * rng.standard_normal(n))[:, None] * direction


def test_sphere_fit_recovers_centre_and_radius() -> None:
    rng = np.random.default_rng(1)
    centre = np.array([10.0, -20.0, 480.0])
    fit = fit_sphere(_cap(centre, 12.7, 20000, 0.01, rng))
    np.testing.assert_allclose(fit.centre, centre, atol=5e-4)
    assert abs(fit.radius - 12.7) < 5e-4 and abs(np.std(fit.residuals) - 0.01) < 5e-4


def test_two_spheres_are_found_among_background_points() -> None:
    rng = np.random.default_rng(2)
    a, b = np.array([-100.0, 0.0, 500.0]), np.array([100.0, 5.0, 495.0])
    wall = np.column_stack(
        [rng.uniform(-150, 150, 30000), rng.uniform(-100, 100, 30000), np.full(30000, 520.0)]
    )
    points = np.concatenate([_cap(a, 12.7, 5000, 0.01, rng), _cap(b, 12.7, 5000, 0.01, rng), wall])
    spheres = find_spheres(points, 12.7, count=2)
    centres = sorted((s.centre for s in spheres), key=lambda c: c[0])
    np.testing.assert_allclose(centres[0], a, atol=2e-3)
    np.testing.assert_allclose(centres[1], b, atol=2e-3)


def test_plane_and_trimmed_range() -> None:
    rng = np.random.default_rng(3)
    n = 50000
    points = np.column_stack(
        [rng.uniform(-140, 140, n), rng.uniform(-30, 30, n), 0.01 * rng.standard_normal(n)]
    )
    points[:100, 2] += 5.0  # 0.2 % wild points: left out by the 0.3 % rule
    fit = find_plane(points)
    assert abs(abs(fit.normal[2]) - 1) < 1e-6
    flatness = trimmed_range(fit.residuals)
    assert 0.05 < flatness < 0.1  # about +-4 sigma of the noise, without the wild points
