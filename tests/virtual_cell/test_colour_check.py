"""The colour pipeline end to end on the virtual cell, against the true colours: held-out
reflectances through the whole pipeline, and highlights on lacquer kept out of the colour."""

from __future__ import annotations

import numpy as np
import pytest

import cell.checks.colour as check
from cell.calibrate.colour import calibrate_colour_job
from cell.checks.colour_section import measure_section_colour
from cell.sim.scoring.referee import VirtualReferee
from cell.sim.stagehand import VirtualStagehand
from headdriver.calibration.file import HeadCalibration
from scancolour.point_colour import ColourSettings


@pytest.fixture(scope="module")
def colour_cell(cell_facing, demo_site):
    devices, truth, station = cell_facing(0.2, 7)
    head = HeadCalibration(
        "virtual-truth", truth.head.cameras, truth.head.T_head_cams, truth.head.projector
    )
    calibration = calibrate_colour_job(
        devices,
        demo_site,
        head,
        section="north-panel-A",
        place_chart=VirtualStagehand(truth).place_colour_chart,
    )
    VirtualStagehand(truth).remove_artefact(calibration.chart)
    return devices, truth, station, head, calibration


def test_held_out_colours_are_measured_near_what_the_camera_can_reach(colour_cell) -> None:
    devices, truth, station, head, calibration = colour_cell
    results = [
        check.measure_held_out(
            devices, VirtualStagehand(truth), station, head, calibration, spec, tilt
        )
        for spec, tilt in zip(check.cie2017_sample_specs(), check.HELD_OUT_TILTS_DEG, strict=True)
    ]
    de = np.concatenate([r.de2000 for r in results])
    floor = np.concatenate([r.floor_de2000 for r in results])
    assert len(de) == 99
    assert de.mean() <= 2.0 and de.max() <= 6.0, (de.mean(), de.max())
    assert de.mean() <= 1.25 * floor.mean(), (de.mean(), floor.mean())


def _lacquer_lightness_error(section, settings_lab: np.ndarray) -> float:
    lacquer = section.finish == section.finish_names.index("lacquer")
    rows = lacquer & np.isfinite(settings_lab).all(axis=1)
    return float(np.percentile(np.abs(settings_lab[rows, 0] - section.true_lab[rows, 0]), 90))


def test_highlights_on_lacquer_are_kept_out_of_the_colour(colour_cell, monkeypatch) -> None:
    devices, truth, station, head, calibration = colour_cell
    screened = measure_section_colour(
        devices, VirtualReferee(truth), station, head, calibration, (600.0, 500.0)
    )
    monkeypatch.setattr(
        "cell.checks.colour_section.scan_colour",
        lambda *a, **k: check.scan_colour(
            *a, **{**k, "settings": ColourSettings(specular_cone_deg=0.0)}
        ),
    )
    unscreened = measure_section_colour(
        devices, VirtualReferee(truth), station, head, calibration, (600.0, 500.0)
    )
    with_cone, without = (
        _lacquer_lightness_error(screened, screened.lab),
        _lacquer_lightness_error(unscreened, unscreened.lab),
    )
    assert without > 5.0, "the section's lacquer shows highlights"
    assert with_cone < 0.3 * without and with_cone < 3.0, (with_cone, without)
