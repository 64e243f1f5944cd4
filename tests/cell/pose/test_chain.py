"""The pose chain of a measurement: its record keeps every link and the calibration ids, and
``T_room_head`` is rebuilt from it exactly, also with a hand-eye calibration redone later."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from cell.calibrate.hand_eye.file import HandEyeCalibration
from cell.checks.neighbours import misalignment_mm, neighbour_spots
from cell.design import NOMINAL_CELL
from cell.pose.chain import NOMINAL_SOURCE, T_room_head_of, chain_record, head_facing
from cell.pose.positioning import Station, spot_on_section
from headdriver.head_design import NOMINAL_HEAD


def _pose(angles_deg, translation_mm) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = (
        Rotation.from_euler("xyz", angles_deg, degrees=True).as_matrix(),
        translation_mm,
    )
    return T


T_ROOM_PLATFORM = _pose([0, 0, 90], [2500.0, 800.0, 0.0])
T_BASE_FLANGE = _pose([-90, 10, 5], [150.0, -900.0, 300.0])


def test_record_carries_links_ids_and_the_product() -> None:
    hand_eye = HandEyeCalibration.new(
        _pose([0.5, -0.2, 0.1], [1.0, -71.0, 141.5]), "head-1", np.eye(4), {}
    )
    record = chain_record(T_ROOM_PLATFORM, 1500.0, T_BASE_FLANGE, hand_eye)
    expected = (
        T_ROOM_PLATFORM
        @ NOMINAL_CELL.T_platform_base(1500.0)
        @ T_BASE_FLANGE
        @ hand_eye.T_flange_head
    )
    assert np.allclose(record["T_room_head"], expected, atol=1e-9)
    assert (
        record["hand_eye_calibration_id"] == hand_eye.id
        and record["hand_eye_head_calibration_id"] == "head-1"
    )
    assert np.allclose(T_room_head_of(record), expected, atol=1e-9)


def test_without_hand_eye_the_record_says_nominal() -> None:
    record = chain_record(T_ROOM_PLATFORM, 500.0, T_BASE_FLANGE, None)
    assert (
        record["hand_eye_calibration_id"] is None
        and record["T_flange_head_source"] == NOMINAL_SOURCE
    )
    assert np.allclose(record["T_flange_head"], NOMINAL_HEAD.T_flange_head())


def test_rebuilt_with_a_calibration_redone_later() -> None:
    record = chain_record(T_ROOM_PLATFORM, 2500.0, T_BASE_FLANGE, None)
    redone = HandEyeCalibration.new(
        _pose([0.0, 0.0, 1.0], [0.0, -70.0, 145.0]), "head-2", np.eye(4), {}
    )
    rebuilt = T_room_head_of(record, redone)
    expected = (
        np.asarray(record["T_room_head"])
        @ np.linalg.inv(NOMINAL_HEAD.T_flange_head())
        @ redone.T_flange_head
    )
    assert np.allclose(rebuilt, expected, atol=1e-9)


def test_misalignment_of_known_errors(demo_site) -> None:
    """Neighbours whose believed poses are off by known rigid motions: 1 mm apart exactly where
    one is shifted by 1 mm; 0 where every pose is off by the same motion."""
    station = Station.first_of(demo_site, "north-panel-A")
    wall = station.wall
    true = []
    for u, v in neighbour_spots(station):
        true.append(
            head_facing(spot_on_section(station, u, v), wall.normal, wall.u_axis, distance_mm=500.0)
        )
    common = _pose([0.2, -0.1, 0.3], [5.0, -3.0, 2.0])
    assert max(misalignment_mm(station, [common @ T for T in true], true)) < 1e-9
    shifted = [
        (_pose([0, 0, 0], [1.0, 0, 0]) if k == 4 else np.eye(4)) @ T for k, T in enumerate(true)
    ]
    pairs = misalignment_mm(station, shifted, true)
    assert (
        len(pairs) == 12 and np.isclose(max(pairs), 1.0) and sorted(pairs)[-5] < 1e-9
    )  # the centre's 4 pairs only
