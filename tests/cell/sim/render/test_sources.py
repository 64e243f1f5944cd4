"""The six measuring lights: spectra near 5650 K, each its own, placed as the design says."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cell.design import COLUMN_LIGHTS, NOMINAL_CELL
from cell.pose.positioning import Station, face_spot, set_up
from cell.sim.render.radiometry import correlated_colour_temperature
from cell.sim.render.sources import light_sources
from cell.sim.render.view import place_sources
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.parse import load_site


def test_light_spectra_are_distinct_and_near_5650_k() -> None:
    sources = light_sources()
    assert len(sources) == 6
    ccts = {name: correlated_colour_temperature(s.spectrum) for name, s in sources.items()}
    assert all(5350 < cct < 6000 for cct in ccts.values()), ccts
    spectra = np.stack([s.spectrum for s in sources.values()])
    assert (
        np.linalg.matrix_rank(spectra, tol=1e-6) >= 2
        and len({round(c) for c in ccts.values()}) == 6
    )


def test_column_lights_form_a_square_more_than_two_metres_from_the_wall() -> None:
    site = load_site(Path(__file__).resolve().parents[4] / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=0.1)
    devices.connect()
    station = Station.first_of(site, "north-panel-A")
    set_up(devices, station)
    face_spot(devices, station, 600.0, 500.0)
    world = truth._world
    placed = place_sources(world.illumination, truth.rig_pose(), truth.head)
    column = np.stack([placed[name].position for name in COLUMN_LIGHTS])
    distance_to_wall = 3200.0 - column[:, 1]
    assert (distance_to_wall > 2000.0).all()
    sides = np.linalg.norm(column[[0, 1, 3, 2]] - column[[1, 3, 2, 0]], axis=1)
    np.testing.assert_allclose(sides, NOMINAL_CELL.column_square_mm, rtol=0.01)
