"""Joining stations: a second platform position that stood centimetres and half a degree off
where it was believed (the platform's error) is found by the plane search and refined by the
ICP stages to within 0.01 mm over the overlap; where the carving repeats along the wall, the
join is flagged and not applied."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation
from test_plane_search import _off, _repeating

from alignment.join import join_stations
from alignment.sequence import moved

from relief import relief, rms_error_mm


def test_a_station_centimetres_off_is_joined() -> None:
    first, second = relief(0.0, 250.0, seed=1), relief(150.0, 420.0, seed=2)
    T_off = np.eye(4)
    T_off[:3, :3] = Rotation.from_euler("y", 0.4, degrees=True).as_matrix()
    T_off[:3, 3] = [15.0, -6.0, 9.0]
    anchor, joined = join_stations([first, moved(second, T_off)])
    overlap = second.points[second.points[:, 0] < 250.0]
    assert anchor is None and not joined.flagged
    assert (
        rms_error_mm(np.eye(4), T_off, overlap) > 15.0
        and rms_error_mm(joined.T_target_source, T_off, overlap) <= 0.01
    )


def test_a_station_off_along_the_wall_and_turned_is_joined() -> None:
    """25 mm along the surface and 0.8 deg about its normal (a ceiling's station) and 0.3 deg
    of tilt: beyond the ICP's initial radius, and a turn RANSAC over matched features may take
    for another."""
    first, second = relief(0.0, 250.0, seed=1), relief(150.0, 420.0, seed=2)
    T_off = _off((25.0, -7.0, 4.0), 0.8, 0.3)
    anchor, joined = join_stations([first, moved(second, T_off)])
    overlap = second.points[second.points[:, 0] < 250.0]
    assert not joined.flagged and rms_error_mm(joined.T_target_source, T_off, overlap) <= 0.01


def test_a_station_over_carving_that_repeats_is_flagged_and_not_applied() -> None:
    first, second = _repeating(0.0, 250.0, 30.0, seed=1), _repeating(150.0, 420.0, 30.0, seed=2)
    anchor, joined = join_stations([first, moved(second, _off((12.0, 0.0, 0.0), 0.0, 0.0))])
    assert joined.flagged and "repeats" in joined.flagged and joined.stage == "plane_search"


def test_the_next_lift_height_over_repeating_carving_is_joined_from_where_it_was_believed() -> None:
    """The platform was not moved: the station is a lift's fraction of a millimetre off, and
    the ICP from there is trusted where the search alone could not tell the repeats apart."""
    first, second = _repeating(0.0, 250.0, 30.0, seed=1), _repeating(150.0, 420.0, 30.0, seed=2)
    T_off = _off((0.4, 0.1, -0.3), 0.0, 0.01)
    anchor, joined = join_stations([first, moved(second, T_off)], platform_moved=[True, False])
    overlap = second.points[second.points[:, 0] < 250.0]
    assert not joined.flagged and joined.stage != "plane_search"
    assert rms_error_mm(joined.T_target_source, T_off, overlap) <= 0.01
