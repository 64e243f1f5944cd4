"""The lights' head-frame geometry from the design and the arm pose, against where the
virtual cell really has them."""

from __future__ import annotations

import numpy as np
import pytest

from cell.measure.lights import lights_in_head
from headdriver.head_design import NOMINAL_HEAD
from scancolour.lighting import LightGeometry, relative_irradiance


@pytest.mark.parametrize("mounting", ["true", "design"])
def test_lights_are_where_the_virtual_cell_has_them(cell_facing, mounting: str) -> None:
    devices, truth, _ = cell_facing(0.05, 5)
    T_flange_head = truth.head.T_flange_head if mounting == "true" else NOMINAL_HEAD.T_flange_head()
    lights = lights_in_head(devices.arm.reported_pose(), T_flange_head)
    true_lights = truth.lights_in_head()
    assert set(lights) == set(true_lights) and len(lights) == 6
    u, v = np.meshgrid(np.linspace(-150, 150, 7), np.linspace(-100, 100, 5))
    points = np.stack(
        [u.ravel(), v.ravel(), np.full(u.size, 500.0)], axis=1
    )  # the measured field, facing the head
    normals = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    for name, light in lights.items():
        position, axis = true_lights[name]
        # mm at most from the arm's absolute error; the design mounting is ~0.8 deg off
        assert np.linalg.norm(np.asarray(light.position_mm) - position) < (
            8.0 if mounting == "true" else 30.0
        ), name
        true_light = LightGeometry(
            name,
            tuple(position),
            tuple(axis / np.linalg.norm(axis)),
            1.0,
            light.reference_distance_mm,
        )
        ratio = relative_irradiance(points, normals, light) / relative_irradiance(
            points, normals, true_light
        )
        assert np.abs(ratio - 1).max() < 0.01, (
            f"{name}: irradiance off by up to {np.abs(ratio - 1).max():.2%}"
        )
    assert np.linalg.norm(lights["column-upper-left"].position_mm) > 1500, (
        "the column stands behind the arm"
    )
