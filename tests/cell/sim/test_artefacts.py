"""Calibration artefacts in the virtual cell look and measure as their certificates say."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from cell.calibrate.artefacts import CharucoSpec, SphereSpec, colorchecker_spec
from cell.sim.artefacts import PatchChart, charuco_board, sphere


@pytest.fixture
def cell_at_centre(cell_facing):
    devices, truth, _ = cell_facing(0.3, 5)
    yield devices, truth
    devices.close()


def _in_front(truth, x_mm: float, y_mm: float, distance_mm: float) -> np.ndarray:
    """A flat artefact's pose: axes parallel to the head's, its origin at (x, y, distance)."""
    offset = np.eye(4)
    offset[:3, 3] = (x_mm, y_mm, distance_mm)
    return truth.rig_pose().T_room_head @ offset


def _white_image(devices, exposure_ms: float = 50.0) -> np.ndarray:
    devices.projector.load_sequence([np.full((800, 1280), 255, dtype=np.uint8)])
    devices.projector.show(0)
    return devices.cameras[0].capture(exposure_ms)


def test_charuco_corners_are_detected_where_the_camera_model_projects_them(cell_at_centre) -> None:
    devices, truth = cell_at_centre
    spec = CharucoSpec()
    width, height = spec.size_mm
    T_room_board = _in_front(truth, -width / 2, -height / 2, 480.0)
    truth.room.place(charuco_board(T_room_board, spec))
    raw = _white_image(devices)
    grey = cv2.cvtColor(np.clip(raw / 16, 0, 255).astype(np.uint8), cv2.COLOR_BayerRG2GRAY)
    corners, ids, _, _ = cv2.aruco.CharucoDetector(spec.board()).detectBoard(grey)
    assert ids is not None and len(ids) > 40
    board_points = spec.board().getChessboardCorners()[ids.ravel()].astype(np.float64)
    view = truth.views()[0]
    T_cam_board = np.linalg.inv(view.T_room_cam) @ T_room_board
    in_camera = board_points @ T_cam_board[:3, :3].T + T_cam_board[:3, 3]
    expected = view.camera.project(in_camera)
    error = np.linalg.norm(corners.reshape(-1, 2) - expected, axis=1)
    assert np.median(error) < 0.15 and error.max() < 0.5, error


def test_sphere_points_lie_at_the_certified_radius(cell_at_centre) -> None:
    devices, truth = cell_at_centre
    spec = SphereSpec()
    truth.room.place(sphere(_in_front(truth, 0.0, 0.0, 450.0), spec))
    view = truth.views()[0]
    ball = truth.room.artefacts["sphere"]
    on_ball = view.hits.surface == view_surface_index(truth, "sphere")
    assert on_ball.sum() > 1000
    radius = np.linalg.norm(ball.to_local(view.hits.points[on_ball]), axis=1)
    np.testing.assert_allclose(radius, spec.diameter_mm / 2, atol=1e-6)


def view_surface_index(truth, name: str) -> int:
    """Index of the surface ``name`` in the current view's snapshot (its hits' label)."""
    view = truth.views()[0]
    labels = {int(i) for i in np.unique(view.hits.surface) if i >= 0}
    for index in labels:
        rows = np.flatnonzero(view.hits.surface == index)[:1]
        if abs(truth.room.artefacts[name].surface_distance(view.hits.points[rows])[0]) < 1e-6:
            return index
    raise AssertionError(f"{name} not in view")


def test_colour_chart_patches_are_their_reference_colours(cell_at_centre) -> None:
    devices, truth = cell_at_centre
    spec = colorchecker_spec()
    width, height = spec.size_mm
    T_room_chart = _in_front(truth, -width / 2, -height / 2, 470.0)
    truth.room.place(PatchChart(T_room_chart, spec))
    devices.lights.switch_on("head-left")
    raw = devices.cameras[0].capture(150.0).astype(float) - 64.0
    view = truth.views()[0]
    T_chart_room = np.linalg.inv(T_room_chart)
    local = view.hits.points @ T_chart_room[:3, :3].T + T_chart_room[:3, 3]
    means = []
    for name in (
        "white 9.5 (.05 D)",
        "neutral 6.5 (.44 D)",
        "neutral 5 (.70 D)",
        "black 2 (1.5 D)",
    ):
        cx, cy = spec.patch_centre_mm(spec.names.index(name))
        inside = (
            (np.abs(local[:, 0] - cx) < 6)
            & (np.abs(local[:, 1] - cy) < 6)
            & (np.abs(local[:, 2]) < 0.01)
        )
        means.append(raw.ravel()[inside].mean())
    assert means[0] > means[1] > means[2] > means[3] > 0
    # the neutral patches' reflectances are close to 0.90, 0.59, 0.36, 0.03: check the ratios
    reference = [
        np.mean(spec.spectra[spec.names.index(n)][20:60])
        for n in ("white 9.5 (.05 D)", "neutral 5 (.70 D)")
    ]
    assert means[0] / means[2] == pytest.approx(reference[0] / reference[1], rel=0.08)
