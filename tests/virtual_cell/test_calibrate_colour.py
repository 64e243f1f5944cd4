"""Colour calibration on the virtual cell: the chart is found where it really is, the
corrected patch colours agree between lights, and 12 models come out chosen by
leave-one-out."""

from __future__ import annotations

import numpy as np
import pytest

import cell.calibrate.colour as job
from cell.cli.main import main
from cell.sim.stagehand import VirtualStagehand
from headdriver.calibration.file import HeadCalibration
from scancolour.calibration_file import ColourCalibration

CHART_MOUNTING_MM = np.array(
    [3.5, -2.5]
)  # where VirtualStagehand(truth).place_colour_chart puts it in the chart plane


@pytest.fixture(scope="module")
def calibrated(cell_facing, demo_site):
    devices, truth, _ = cell_facing(0.2, 6)
    head = truth.head
    seen = {}
    locate = job.locate

    def recording_locate(*args):
        seen["located"] = locate(*args)
        return seen["located"]

    job.locate = recording_locate
    try:
        calibration = job.calibrate_colour_job(
            devices,
            demo_site,
            HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector),
            section="north-panel-A",
            place_chart=VirtualStagehand(truth).place_colour_chart,
        )
    finally:
        job.locate = locate
    return calibration, seen["located"]


def test_the_chart_is_found_where_it_was_mounted(calibrated) -> None:
    _, located = calibrated
    assert np.abs(located.shift_mm - CHART_MOUNTING_MM).max() <= 1.5, located.shift_mm
    assert all(len(rows) > 100 for camera in located.patch_rows for rows in camera)


def test_corrected_patch_colours_agree_between_the_two_head_lights(calibrated) -> None:
    calibration, _ = calibrated
    left, right = (
        calibration.pair("cam0", "head-left").patch_rgb,
        calibration.pair("cam0", "head-right").patch_rgb,
    )
    bright = left[:, 1] > 0.2 * left[:, 1].max()  # the dark patches are noisier
    ratio = (
        left[bright] / right[bright]
    )  # the lights differ in strength and spectrum, not in where they reach
    spread = ratio.std(axis=0) / ratio.mean(axis=0)
    assert spread.max() < 0.02, (
        f"corrected colours differ between the lights by up to {spread.max():.1%} from patch to "
        f"patch"
    )


def test_twelve_models_chosen_by_leave_one_out(calibrated, tmp_path) -> None:
    calibration, _ = calibrated
    assert len(calibration.pairs) == 12
    for pair in calibration.pairs:
        fitted = [r for r in pair.reports if not r.skipped]
        assert pair.selected.loo_mean_de2000 == min(r.loo_mean_de2000 for r in fitted)
        assert pair.selected.loo_mean_de2000 < 1.6 and pair.model.form.terms < 20
    calibration.save(tmp_path / "colour.json")
    loaded = ColourCalibration.load(tmp_path / "colour.json")
    rgb = calibration.pairs[3].patch_rgb
    np.testing.assert_array_equal(
        loaded.pairs[3].model.apply(rgb), calibration.pairs[3].model.apply(rgb)
    )


def test_colour_calibration_needs_a_head_calibration(tmp_path, capsys) -> None:
    assert (
        main(
            [
                "calibrate",
                "colour",
                "--sim",
                "--scale",
                "0.05",
                "--calibration",
                str(tmp_path / "none.json"),
            ]
        )
        == 2
    )
    assert "cell calibrate head" in capsys.readouterr().err
