"""Shared helpers for tests that need the virtual cell.

Tests mirror the package tree; end-to-end tests (jobs and commands run on the virtual cell)
live in tests/virtual_cell/ and carry the ``virtual_cell`` marker, so that
``pytest -m "not virtual_cell"`` runs the unit tests alone."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from cell.pose.positioning import Station, face_spot, set_up
from cell.sim.stagehand import VirtualStagehand
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.model import Site
from cell.site.parse import load_site

DEMO_SITE = Path(__file__).resolve().parents[1] / "sites" / "demo-cabinet.toml"
DEMO_SCALE = 0.15
END_TO_END = Path(__file__).resolve().parent / "virtual_cell"


SHARED_FIXTURES = ("demo_output", "run_calibrations")
"""Session fixtures that take minutes: under pytest-xdist (``-n 2 --dist loadgroup``) the tests
that use one run in one worker, so that it is made once."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if END_TO_END in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.virtual_cell)
        shared = [name for name in SHARED_FIXTURES if name in getattr(item, "fixturenames", ())]
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))


@pytest.fixture(scope="session")
def demo_output(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """`cell demo --scale 0.15` (made once a session, about 3 minutes): its output folder and
    the finished process. Its head calibration (seed 2026, 12 views) also serves the tests
    of `cell calibrate head`."""
    out = tmp_path_factory.mktemp("demo")
    result = subprocess.run(
        [sys.executable, "-m", "cell", "demo", "--scale", str(DEMO_SCALE), "--out", str(out)],
        cwd=DEMO_SITE.parents[1],
        capture_output=True,
        text=True,
        timeout=900,
    )
    return out, result


@pytest.fixture(scope="session")
def demo_site() -> Site:
    return load_site(DEMO_SITE)


@pytest.fixture(scope="session")
def cell_facing(demo_site: Site) -> Callable:
    """``cell_facing(scale, seed, u_mm=600, v_mm=500, distance_mm=500)``: a connected virtual
    cell at the demo section's first station, head facing that section spot; returns
    (devices, truth, station)."""

    def make(
        scale: float,
        seed: int,
        u_mm: float = 600.0,
        v_mm: float = 500.0,
        distance_mm: float = 500.0,
    ):
        devices, truth = build_virtual_cell(demo_site, scale=scale, seed=seed)
        devices.connect()
        station = Station.first_of(demo_site, "north-panel-A")
        set_up(devices, station)
        face_spot(devices, station, u_mm, v_mm, distance_mm=distance_mm)
        return devices, truth, station

    return make


@pytest.fixture(scope="session")
def run_calibrations(tmp_path_factory, demo_site: Site) -> Path:
    """A folder with ``head-calibration.json`` (the virtual head's own, scale 0.1, seed 4) and
    ``colour-calibration.json`` fitted through it (made once a session), for runs at that
    scale and seed."""
    from cell.calibrate.colour import calibrate_colour_job
    from headdriver.calibration.file import HeadCalibration

    folder = tmp_path_factory.mktemp("run-calibrations")
    devices, truth = build_virtual_cell(demo_site, scale=0.1, seed=4)
    head = HeadCalibration(
        "virtual-truth",
        truth.head.cameras,
        truth.head.T_head_cams,
        truth.head.projector,
        camera_serials=tuple(truth.head.serials),
    )
    head.save(folder / "head-calibration.json")
    devices.connect()
    try:
        colour = calibrate_colour_job(
            devices,
            demo_site,
            head,
            section="north-panel-A",
            place_chart=VirtualStagehand(truth).place_colour_chart,
        )
    finally:
        devices.close()
    colour.save(folder / "colour-calibration.json")
    return folder
