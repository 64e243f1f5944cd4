"""A flat lacquered panel with strong colour texture and no relief: geometry alone cannot
hold a slide along the surface (point-to-plane ICP leaves the panel 0.84 mm off, and held to
its geometry it does not wander either), the data layer (saturation feature, its texture
stage) registers it to 0.0055 mm."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest
from scipy.spatial.transform import Rotation

from alignment.cloud import Cloud, to_open3d
from alignment.icp import align, is_flat
from alignment.texture import hsl_saturation, texture_feature

from relief import painted_panel


def _panel(x0: float, x1: float, seed: int) -> tuple[Cloud, np.ndarray, np.ndarray, np.ndarray]:
    """The painted panel (relief.painted_panel) over [x0, x1] mm: its cloud, CIELab, camera and
    pixel."""
    points, normals, lab, pixel = painted_panel(x0, x1, seed=seed)
    return Cloud(points, normals), lab, np.zeros(len(points), np.uint8), pixel


def _with_feature(cloud: Cloud, lab: np.ndarray, camera: np.ndarray, pixel: np.ndarray) -> Cloud:
    return Cloud(cloud.points, cloud.normals, texture_feature(cloud.points, lab, camera, pixel))


def _moved(cloud: Cloud, T: np.ndarray) -> Cloud:
    return Cloud(cloud.points @ T[:3, :3].T + T[:3, 3], cloud.normals @ T[:3, :3].T, cloud.feature)


def _in_plane_error_mm(T_estimate: np.ndarray, T_off: np.ndarray, points: np.ndarray) -> float:
    T = T_estimate @ T_off
    return float(np.sqrt(np.mean(np.sum((points @ T[:3, :3].T + T[:3, 3] - points) ** 2, axis=1))))


@pytest.fixture(scope="module")
def panels() -> tuple[Cloud, Cloud, np.ndarray]:
    source, target = _panel(0.0, 60.0, 1), _panel(30.0, 90.0, 2)
    T_off = np.eye(4)
    T_off[:3, :3] = Rotation.from_euler("z", 0.3, degrees=True).as_matrix()
    T_off[:3, 3] = [0.9, -0.5, 0.2]
    return _moved(_with_feature(*source), T_off), _with_feature(*target), T_off


def _plain_point_to_plane(source: Cloud, target: Cloud) -> np.ndarray:
    """Open3D's point-to-plane ICP as it is (not held to the geometry), at the detailed stage's
    radius."""
    registration = o3d.pipelines.registration
    fit = registration.registration_icp(
        to_open3d(source, None),
        to_open3d(target, None),
        0.5,
        np.eye(4),
        registration.TransformationEstimationPointToPlane(),
        registration.ICPConvergenceCriteria(max_iteration=50),
    )
    return np.array(fit.transformation)


def test_geometry_alone_slides_and_the_data_layer_registers(panels) -> None:
    source, target, T_off = panels
    overlap = (np.linalg.inv(T_off)[:3, :3] @ source.points.T).T + np.linalg.inv(T_off)[:3, 3]
    overlap = overlap[overlap[:, 0] >= 30.0]
    start_mm = _in_plane_error_mm(np.eye(4), T_off, overlap)
    plain_mm = _in_plane_error_mm(_plain_point_to_plane(source, target), T_off, overlap)
    geometric = align(source, target, data_layer=False)
    textured = align(source, target)
    geometric_mm = _in_plane_error_mm(geometric.T_target_source, T_off, overlap)
    textured_mm = _in_plane_error_mm(textured.T_target_source, T_off, overlap)
    print(
        f"flat panel: start {start_mm:.3f} mm, plain geometric ICP {plain_mm:.3f} mm, held "
        f"geometric {geometric_mm:.3f} mm, "
        f"data layer {textured_mm:.4f} mm"
    )
    assert (
        is_flat(target)
        and textured.stage == "data_layer"
        and textured.stages[-1].feature_agreement >= 0.9
    )
    assert plain_mm > 0.3, (
        start_mm,
        plain_mm,
    )  # nothing holds it along the plane: 0.84 of the 0.86 mm stay
    # held to its geometry, ICP leaves the plane's three free motions where they were: no drift, no
    # gain
    assert geometric.stages[-1].weak_directions == 3 and abs(geometric_mm - start_mm) < 0.05, (
        start_mm,
        geometric_mm,
    )
    assert textured_mm <= 0.02 and not textured.flagged, textured_mm


def test_a_texture_that_disagrees_is_not_used(panels) -> None:
    """Where the two measurements' features do not agree (here the target's shuffled, as
    view-dependent gilt or noise would leave it), the data layer's result is not used."""
    source, target, T_off = panels
    shuffled = Cloud(
        target.points,
        target.normals,
        np.random.default_rng(2).permutation(target.feature),
        target.spacing_mm,
    )
    result = align(source, shuffled)
    assert result.stage == "detailed" and all(
        s.feature_agreement < 0.6 for s in result.stages if s.name == "data_layer"
    )
    assert np.allclose(
        result.T_target_source[:2, 3], 0.0, atol=0.05
    )  # left where the cell put it along the plane


def test_a_pair_already_in_place_keeps_what_the_texture_holds(panels) -> None:
    """From the cell's poses (the texture's move limited to the arm's errors), a pair the
    geometry left in place along the plane keeps the texture's hold on it for the pose graph,
    though the texture can hardly raise its agreement there."""
    source, target, T_off = panels
    in_place = _moved(source, np.linalg.inv(T_off))
    result = align(in_place, target, texture_max_move_mm=0.3)
    held = result.stages[-1].information
    assert result.stage == "data_layer" and held[3, 3] > 0 and held[4, 4] > 0
    assert (
        _in_plane_error_mm(
            result.T_target_source, np.eye(4), in_place.points[in_place.points[:, 0] >= 30.0]
        )
        < 0.005
    )


def test_saturation_ignores_shading() -> None:
    rgb = np.array([[0.8, 0.2, 0.2], [0.4, 0.1, 0.1], [0.5, 0.5, 0.5]])
    s = hsl_saturation(rgb)
    assert s[0] == pytest.approx(s[1]) and s[2] == 0.0
