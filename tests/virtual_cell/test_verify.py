"""The VDI/VDE 2634-2 acceptance test on the virtual cell at reduced resolution, with the
head's true calibration: what is left is the measurement itself (phase noise, HDR, filtering,
triangulation), scored against the artefacts' certified dimensions and the true relief."""

from __future__ import annotations

import numpy as np
import pytest

from cell.checks.verify import PLACEMENTS, run_verify
from cell.sim.scoring.referee import VirtualReferee
from cell.sim.stagehand import VirtualStagehand
from cell.sim.virtual_cell import build_virtual_cell
from headdriver.calibration.file import HeadCalibration


@pytest.fixture(scope="module")
def figures(demo_site) -> dict:
    devices, truth = build_virtual_cell(demo_site, scale=0.2, seed=31)
    devices.connect()
    head = truth.head
    calibration = HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector)
    try:
        return run_verify(
            devices,
            VirtualStagehand(truth),
            VirtualReferee(truth),
            demo_site,
            calibration,
            section="north-panel-A",
            scale=0.2,
        )
    finally:
        devices.close()


def test_every_placement_is_measured_and_found(figures) -> None:
    assert [p["kind"] for p in figures["positions"]] == [p.kind for p in PLACEMENTS]
    depths = [p["centre_mm"][2] for p in figures["positions"]]
    assert max(depths) - min(depths) >= 90, "the placements span the measurement volume in depth"
    assert all(p["points"] > 1000 for p in figures["positions"])


def test_sizes_and_lengths_match_the_certificates(figures) -> None:
    # true calibration: size and length errors are the noise on a fit of thousands of points
    assert figures["probing_size_mm"] <= 0.01
    assert figures["sphere_spacing_mm"] <= 0.01


def test_form_figures_are_what_the_phase_noise_allows(figures) -> None:
    assert figures["flatness_mm"] <= 0.05
    assert 0.7 <= figures["noise_floor_ratio"] <= 1.3
    for placement in figures["positions"]:
        if placement["kind"] == "plane":
            assert 0.7 <= placement["noise_ratio"] <= 1.3


def test_demo_section_relief_and_hdr(figures) -> None:
    assert figures["relief_rms_mm"] <= 0.02
    assert figures["outlier_fraction"] <= 1e-4
    assert figures["valid_fraction_hdr"] > figures["valid_fraction_best_single"]
    assert np.isclose(figures["point_spacing_mm"], 0.09 / 0.2, rtol=0.25), (
        "spacing follows the camera pixel on the wall"
    )
