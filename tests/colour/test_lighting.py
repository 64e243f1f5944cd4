"""The per-point light geometry against cases worked by hand."""

from __future__ import annotations

import numpy as np
import pytest

from scancolour.lighting import LightGeometry, relative_irradiance

LIGHT = LightGeometry(
    "panel", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), emission_exponent=1.0, reference_distance_mm=500.0
)


def test_the_reference_point_gets_one_and_distance_falls_off_as_its_square() -> None:
    points = np.array([[0.0, 0.0, 500.0], [0.0, 0.0, 1000.0], [0.0, 0.0, 250.0]])
    facing = np.tile([0.0, 0.0, -1.0], (3, 1))
    np.testing.assert_allclose(
        relative_irradiance(points, facing, LIGHT), [1.0, 0.25, 4.0], rtol=1e-12
    )


def test_off_axis_emission_and_incidence_multiply() -> None:
    angle = np.radians(60.0)
    point = np.array(
        [[500.0 * np.sin(angle), 0.0, 500.0 * np.cos(angle)]]
    )  # 500 mm away, 60 deg off the axis
    facing_light = -point / np.linalg.norm(point)
    facing_axis = np.array(
        [[0.0, 0.0, -1.0]]
    )  # the wall faces the light's axis: incidence 60 deg too
    assert relative_irradiance(point, facing_light, LIGHT)[0] == pytest.approx(0.5, rel=1e-12)
    assert relative_irradiance(point, facing_axis, LIGHT)[0] == pytest.approx(0.25, rel=1e-12)
    narrow = LightGeometry(
        "spot", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), emission_exponent=4.0, reference_distance_mm=500.0
    )
    assert relative_irradiance(point, facing_light, narrow)[0] == pytest.approx(0.5**4, rel=1e-12)


def test_surfaces_facing_away_and_points_behind_the_panel_get_nothing() -> None:
    points = np.array([[0.0, 0.0, 500.0], [0.0, 0.0, -500.0]])
    normals = np.array(
        [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
    )  # the first faces away; the second is behind the panel
    np.testing.assert_array_equal(relative_irradiance(points, normals, LIGHT), [0.0, 0.0])


def test_a_light_moved_into_another_frame_lights_the_moved_points_alike() -> None:
    rng = np.random.default_rng(3)
    angle = np.radians(25.0)
    T = np.eye(4)
    T[:3, :3] = [[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]]
    T[:3, 3] = [120.0, -40.0, 900.0]
    light = LightGeometry(
        "column",
        (300.0, 200.0, -100.0),
        tuple(np.array([-0.3, -0.2, 1.0]) / np.linalg.norm([-0.3, -0.2, 1.0])),
    )
    points = rng.uniform(-200, 200, (50, 3)) + [0, 0, 800]
    normals = np.tile([0.0, 0.0, -1.0], (50, 1))
    before = relative_irradiance(points, normals, light)
    after = relative_irradiance(
        points @ T[:3, :3].T + T[:3, 3], normals @ T[:3, :3].T, light.moved(T)
    )
    np.testing.assert_allclose(after, before, rtol=1e-9)
    assert (before > 0).all()


def test_a_light_with_a_bad_axis_is_refused() -> None:
    with pytest.raises(ValueError, match="unit vector"):
        LightGeometry("bad", (0.0, 0.0, 0.0), (0.0, 0.0, 2.0))


def test_the_mirror_angle_is_zero_where_the_camera_sees_the_lights_reflection() -> None:
    from scancolour.lighting import mirror_angle_deg

    light = LightGeometry("panel", (-100.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    camera = np.array([100.0, 0.0, 0.0])
    points = np.array([[0.0, 0.0, 500.0], [0.0, 0.0, 500.0]])
    tilt = np.radians(10.0)
    normals = np.array(
        [[0.0, 0.0, -1.0], [np.sin(tilt), 0.0, -np.cos(tilt)]]
    )  # facing back; tilted by 10 deg
    np.testing.assert_allclose(
        mirror_angle_deg(points, normals, camera, light), [0.0, 10.0], atol=1e-9
    )
