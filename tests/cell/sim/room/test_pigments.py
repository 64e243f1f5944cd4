"""Pigments and finishes of the virtual room: measured spectra, CIELab, gold."""

from __future__ import annotations

import numpy as np
import pytest
from colour.quality.cfi2017 import load_TCS_CIE2017

import colour
from cell.sim.room.pigments import (
    GOLD_NM,
    GOLD_R,
    PIGMENT_TARGETS_LAB,
    gold_reflectance,
    historic_finishes,
    historic_pigments,
    mixture_lab,
    reflectance_matrix,
    reflectance_to_lab,
)
from cell.sim.room.spectral import SPECTRAL_SHAPE, WAVELENGTHS_NM, resampled


def test_pigment_lab_near_targets() -> None:
    pigments = historic_pigments()
    assert [p.name for p in pigments] == list(PIGMENT_TARGETS_LAB)
    for p in pigments:
        lab = reflectance_to_lab(p.reflectance)
        de = np.linalg.norm(lab - np.array(PIGMENT_TARGETS_LAB[p.name]))
        assert de < 15.0, (p.name, lab, de)
        assert p.reflectance.shape == (81,) and p.reflectance.dtype == np.float64
        assert 0.0 <= p.reflectance.min() and p.reflectance.max() <= 1.0
        assert "rawtoaces_v1" in p.source


def test_pigments_are_not_calibration_or_held_out_spectra() -> None:
    reserved = [resampled(sd) for sd in colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"].values()]
    reserved += [resampled(sd) for sd in colour.SDS_COLOURCHECKERS["BabelColor Average"].values()]
    reserved += [resampled(sd) for sd in load_TCS_CIE2017(SPECTRAL_SHAPE).to_sds()]
    table = np.stack(reserved)
    for p in historic_pigments():
        closest = np.abs(table - p.reflectance).max(axis=1).min()
        assert closest > 1e-3, p.name


def test_reflectance_arrays_are_read_only() -> None:
    p = historic_pigments()[0]
    with pytest.raises(ValueError):
        p.reflectance[0] = 0.5


def test_lab_of_flat_grey_is_scaled_and_d65_neutral() -> None:
    lab = reflectance_to_lab(np.full(81, 0.5))
    expected_l = 116.0 * 0.5 ** (1.0 / 3.0) - 16.0  # Y = 0.5 on a 0-1 scale
    np.testing.assert_allclose(lab, [expected_l, 0.0, 0.0], atol=0.05)


def test_lab_of_batches_keeps_leading_shape() -> None:
    refl = reflectance_matrix(historic_pigments())
    lab = reflectance_to_lab(np.stack([refl, refl]))
    assert lab.shape == (2, 6, 3)
    np.testing.assert_allclose(lab[1], lab[0])


def test_mixture_lab_is_lab_of_the_mixed_reflectance() -> None:
    pigments = historic_pigments()
    w = np.array([[0.5, 0.5, 0, 0, 0, 0], [0, 0, 0.2, 0.3, 0.5, 0.0], [1, 0, 0, 0, 0, 0]])
    lab = mixture_lab(w, pigments)
    assert lab.shape == (3, 3)
    direct = reflectance_to_lab(w @ reflectance_matrix(pigments))
    np.testing.assert_allclose(lab, direct)
    labs = reflectance_to_lab(reflectance_matrix(pigments))
    assert np.linalg.norm(lab[0] - 0.5 * (labs[0] + labs[1])) > 3.0  # not a mix of Lab values
    np.testing.assert_allclose(lab[2], labs[0], atol=1e-9)


def test_gold_is_yellow_and_follows_johnson_christy() -> None:
    gold = gold_reflectance()
    assert gold.shape == (81,)
    np.testing.assert_allclose(np.interp(GOLD_NM, WAVELENGTHS_NM, gold), GOLD_R, atol=1e-9)
    assert gold[WAVELENGTHS_NM == 650.0] > 2.0 * gold[WAVELENGTHS_NM == 450.0]
    _, a, b = reflectance_to_lab(gold)
    assert b > 30.0 and a > 0.0


def test_finishes() -> None:
    matte, lacquer, gilt = historic_finishes()
    assert (matte.name, lacquer.name, gilt.name) == ("matte", "lacquer", "gilt")
    assert np.all(matte.specular_reflectance == 0.0)
    np.testing.assert_allclose(lacquer.specular_reflectance, 0.04)
    assert 0.06 <= lacquer.roughness <= 0.1 and 0.15 <= gilt.roughness <= 0.25
    assert lacquer.diffuse_scale == 1.0 and 0.1 <= gilt.diffuse_scale <= 0.2
    np.testing.assert_allclose(gilt.specular_reflectance, gold_reflectance())


def test_truth_gives_the_painted_colour_of_the_section() -> None:
    """Points on the red lacquer panel's ground are vermilion; on the black panel, dark."""
    from pathlib import Path

    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site

    site = load_site(Path(__file__).resolve().parents[4] / "sites" / "demo-cabinet.toml")
    _, truth = build_virtual_cell(site, scale=0.1)
    section = truth.room.sections["north-panel-A"]
    u = np.linspace(100, 530, 400)
    v = np.full_like(u, 240.0)  # near the lower edge of the red panel, below most motifs
    points = section.to_room(np.stack([u, v, np.zeros_like(u)], axis=1))
    lab = truth.surface_lab(points)
    red = lab[np.argmax(lab[:, 1])]
    assert red[1] > 30 and red[2] > 20  # vermilion: strongly red and warm
    black = truth.surface_lab(section.to_room(np.array([[660.0, 240.0, 0.0]])))[0]
    assert black[0] < 25
    assert np.isnan(truth.surface_lab(np.array([[0.0, 0.0, 0.0]]))).all()


def test_truth_of_gilding_is_its_body_colour_without_the_specular() -> None:
    """Documentary colour excludes the specular reflection (docs/decisions/0009): on the
    gilt frame the truth is the bole-and-ochre diffuse scaled by the gilt's diffuse_scale,
    far darker than the same pigment painted matte."""
    from pathlib import Path

    from cell.sim.room.pigments import FINISH_INDEX, mixture_lab
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site

    site = load_site(Path(__file__).resolve().parents[4] / "sites" / "demo-cabinet.toml")
    _, truth = build_virtual_cell(site, scale=0.1)
    section = truth.room.sections["north-panel-A"]
    v = np.linspace(100, 600, 200)
    points = section.to_room(np.stack([np.full_like(v, 20.0), v, np.zeros_like(v)], axis=1))
    material = section.materials(points)
    gilt = material.finish == FINISH_INDEX["gilt"]
    assert gilt.sum() > 150
    lab = truth.surface_lab(points[gilt])
    matte_lab = mixture_lab(material.weights[gilt], section.pigments)
    scale = historic_finishes()[FINISH_INDEX["gilt"]].diffuse_scale
    np.testing.assert_allclose(
        lab, mixture_lab(material.weights[gilt] * scale, section.pigments), atol=1e-9
    )
    assert (matte_lab[:, 0] - lab[:, 0] > 25).all()
