"""Decoding virtual captures with the head's true calibration (what calibration must find):
the points land on the true surface, and their scatter is what the phase noise predicts."""

from __future__ import annotations

import numpy as np
import pytest

from cell.measure.acquire import MeasurementSettings, acquire
from cell.sim.artefacts import Plate, flat_pigment
from headdriver.calibration.file import HeadCalibration
from headdriver.decoding.decode import decode_capture


def _true_calibration(truth) -> HeadCalibration:
    head = truth.head
    return HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector)


@pytest.fixture(scope="module")
def section_scan(cell_facing):
    devices, truth, _ = cell_facing(0.2, 21)
    capture = acquire(devices, MeasurementSettings())
    scan, maps = decode_capture(capture, _true_calibration(truth))
    T = truth.rig_pose().T_room_head
    room = scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    distance = truth.room.sections["north-panel-A"].surface_distance(room)
    return scan, maps, distance


def test_points_land_on_the_true_relief(section_scan) -> None:
    scan, _, distance = section_scan
    assert len(scan) > 100_000
    assert np.sqrt(np.mean(distance**2)) < 0.03
    assert np.mean(np.abs(distance) > 0.2) < 1e-4


def test_both_cameras_contribute_and_hdr_adds_pixels(section_scan) -> None:
    scan, maps, _ = section_scan
    assert set(np.unique(scan.camera)) == {0, 1}
    for m in maps:
        decoded = np.isfinite(m.position).mean()
        best_single = m.usable_per_exposure.max() / m.position.size
        assert decoded > best_single  # the gilt and lacquer highlights need the short exposure


def test_scatter_on_a_matte_plane_matches_the_predicted_phase_noise(cell_facing) -> None:
    devices, truth, _ = cell_facing(0.2, 22, distance_mm=600.0)
    T_plate = truth.rig_pose().T_room_head @ np.diag([1.0, 1.0, 1.0, 1.0])
    T_plate[:3, 3] = (
        truth.rig_pose().T_room_head[:3, :3] @ np.array([-200.0, -150.0, 500.0])
        + truth.rig_pose().T_room_head[:3, 3]
    )
    plate = Plate("grey plate", T_plate, (0.0, 0.0), (400.0, 300.0), 10.0)
    plate.pigments = (flat_pigment("grey", 0.18),)
    truth.room.place(plate)
    scan, _ = decode_capture(acquire(devices, MeasurementSettings()), _true_calibration(truth))
    T = truth.rig_pose().T_room_head
    room = scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    distance = plate.surface_distance(room)
    on_plate = np.abs(distance) < 0.5
    assert on_plate.mean() > 0.99
    cos_view = np.abs(scan.normals[on_plate, 2])  # the plate faces the head: along-ray ~ normal
    measured = np.sqrt(np.mean(distance[on_plate] ** 2))
    predicted = np.sqrt(
        np.nanmean((scan.sigma_mm[on_plate] * np.nan_to_num(cos_view, nan=1.0)) ** 2)
    )
    assert abs(np.mean(distance[on_plate])) < 0.005  # no bias with the true calibration
    assert 0.8 < measured / predicted < 1.3, (measured, predicted)
