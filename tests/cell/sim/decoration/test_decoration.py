"""Procedural decoration of a wall section: relief, craquelure, materials."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import RectBivariateSpline

from cell.sim.decoration.shapes import inset_distance
from cell.sim.decoration.wall_section import Decoration
from cell.sim.room.pigments import FINISH_INDEX, mixture_lab


@pytest.fixture(scope="module")
def deco() -> Decoration:
    return Decoration.demo_cabinet(3)


def grid(u0: float, u1: float, v0: float, v1: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    uu, vv = np.meshgrid(np.arange(u0, u1, step), np.arange(v0, v1, step))
    return uu.ravel(), vv.ravel()


def test_size_envelope_and_highest_point_on_a_rosette(deco: Decoration) -> None:
    assert deco.size_mm == (1200.0, 1000.0)
    u, v = grid(0.0, 1200.0, 0.0, 1000.0, 1.0)
    h = deco.macro_height(u, v)
    i = int(np.argmax(h))
    assert 12.0 <= h[i] <= 16.0
    assert h[i] <= deco.relief_envelope_mm and 12.0 <= deco.relief_envelope_mm <= 16.0
    ros = deco.layout.rosette_v
    assert abs(u[i] - deco.layout.pilaster_u) < 24.0 and np.min(np.abs(v[i] - np.array(ros))) < 24.0
    assert h.min() >= deco.lowest_mm
    # the frame is nearly as high, the flat panels are not
    frame = inset_distance(u, v, deco.layout.section) < 57.0
    assert 12.0 < h[frame].max() < h[i]


def test_other_seed_and_size(deco: Decoration) -> None:
    small = Decoration.demo_cabinet(4, width_mm=900.0, height_mm=800.0)
    assert small.size_mm == (900.0, 800.0)
    u, v = grid(0.0, 900.0, 0.0, 800.0, 2.0)
    assert 12.0 < small.macro_height(u, v).max() <= small.relief_envelope_mm


def slope_deg(deco: Decoration, u: np.ndarray, v: np.ndarray) -> float:
    gu, gv = deco.macro_gradient(u, v)
    return float(np.degrees(np.arctan(np.hypot(gu, gv).max())))


def test_steep_edges_on_mouldings(deco: Decoration) -> None:
    line = np.arange(0.0, 100.0, 0.02)
    assert slope_deg(deco, line, np.full_like(line, 500.0)) > 75.0  # frame, then beaded moulding
    p = deco.layout.panels[0]
    bead = np.arange(p.u0 - 14.0, p.u0, 0.02)  # across the beaded moulding only
    for v in np.arange(p.v0 + 100.0, p.v0 + 110.0, 1.0):
        if slope_deg(deco, bead, np.full_like(bead, v)) > 60.0:
            break
    else:
        pytest.fail("no slope > 60 deg on the beaded moulding")


def test_macro_gradient_matches_finite_differences(deco: Decoration) -> None:
    rng = np.random.default_rng(0)
    u = np.concatenate([rng.uniform(0.0, 70.0, 3000), rng.uniform(570.0, 630.0, 3000)])
    v = np.concatenate([rng.uniform(0.0, 1000.0, 3000), rng.uniform(450.0, 550.0, 3000)])
    gu, gv = deco.macro_gradient(u, v)
    e = 5e-4
    fu = (deco.macro_height(u + e, v) - deco.macro_height(u - e, v)) / (2 * e)
    fv = (deco.macro_height(u, v + e) - deco.macro_height(u, v - e)) / (2 * e)
    assert np.abs(gu - fu).max() < 1e-4 and np.abs(gv - fv).max() < 1e-4
    assert np.abs(gu).max() > 3.0 and np.abs(gv).max() > 3.0  # steep parts were sampled


@pytest.mark.parametrize("u0, v0", [(0.0, 300.0), (575.0, 475.0), (50.0, 880.0)])
def test_bicubic_raster_reproduces_macro_relief(deco: Decoration, u0: float, v0: float) -> None:
    step, pad = 0.2, 1.0  # frame edge, rosette, moulding corner patches
    us = np.arange(u0 - pad, u0 + 50.0 + pad + 1e-9, step)
    vs = np.arange(v0 - pad, v0 + 50.0 + pad + 1e-9, step)
    uu, vv = np.meshgrid(us, vs)
    raster = deco.macro_height(uu.ravel(), vv.ravel()).reshape(uu.shape)
    spline = RectBivariateSpline(vs, us, raster, kx=3, ky=3, s=0)
    rng = np.random.default_rng(1)
    pu, pv = rng.uniform(u0, u0 + 50.0, 40000), rng.uniform(v0, v0 + 50.0, 40000)
    truth = deco.macro_height(pu, pv)
    err = spline.ev(pv, pu) - truth
    assert np.ptp(truth) > 5.0  # the patch holds steep relief
    assert np.sqrt(np.mean(err**2)) < 2e-3 and np.abs(err).max() < 10e-3


def crack_crossings(deco: Decoration, v: float) -> list[tuple[float, float]]:
    """(depth, width perpendicular to the crack) of the crack crossings along a line."""
    u = np.arange(200.0, 260.0, 0.0005)
    h, gu, gv = deco.crack_height(u, np.full_like(u, v))
    out = []
    bottoms = np.flatnonzero((h[1:-1] < h[:-2]) & (h[1:-1] <= h[2:]) & (h[1:-1] < -0.02)) + 1
    for b in bottoms:
        depth = -h[b]
        left, right = b, b
        while -h[left] > depth / 2:
            left -= 1
        while -h[right] > depth / 2:
            right += 1
        g = np.hypot(gu[left], gv[left])
        if g > 0.0:
            out.append((depth, (right - left) * 0.0005 * abs(gu[left]) / g))
    return out


def test_crack_width_and_depth(deco: Decoration) -> None:
    found = crack_crossings(deco, 520.0) + crack_crossings(deco, 640.0)
    assert len(found) >= 10
    depth, width = np.median(np.array(found), axis=0)
    assert depth == pytest.approx(0.05, abs=0.005)
    assert width == pytest.approx(0.1, abs=0.02)


def test_cracks_only_on_panels_and_a_network(deco: Decoration) -> None:
    p = deco.layout.panels[1]
    u, v = grid(p.u0 + 5.0, p.u0 + 65.0, p.v0 + 5.0, p.v0 + 65.0, 0.03)
    h = deco.crack_height(u, v)[0]
    cracked = h < -0.025
    assert 0.01 < cracked.mean() < 0.1  # about (0.1 mm / 5 mm cells) x 2 of the area
    assert h.min() >= deco.lowest_mm
    for box in (*deco.layout.bands, deco.layout.pilaster):  # painted band, pilaster
        bu, bv = grid(box.u0, box.u1, box.v0, box.v1, 0.5)
        assert np.all(deco.crack_height(bu, bv)[0] == 0.0)
    frame = grid(0.0, 60.0, 0.0, 1000.0, 0.5)
    assert np.all(deco.crack_height(*frame)[0] == 0.0)
    edge = p.expanded(0.01)  # faded in from the panel border: no step at the moulding
    eu, ev = grid(edge.u0, edge.u0 + 0.02, p.v0, p.v1, 0.01)
    assert np.abs(deco.crack_height(eu, ev)[0]).max() < 1e-9


def test_crack_gradient_matches_finite_differences(deco: Decoration) -> None:
    rng = np.random.default_rng(2)
    p = deco.layout.panels[0]
    u, v = rng.uniform(p.u0, p.u1, 200000), rng.uniform(p.v0, p.v1, 200000)
    h, gu, gv = deco.crack_height(u, v)
    near = np.flatnonzero(h < -0.005)
    u, v, gu, gv = u[near], v[near], gu[near], gv[near]
    e = 1e-5
    fu = (deco.crack_height(u + e, v)[0] - deco.crack_height(u - e, v)[0]) / (2 * e)
    fv = (deco.crack_height(u, v + e)[0] - deco.crack_height(u, v - e)[0]) / (2 * e)
    err = np.hypot(gu - fu, gv - fv)
    assert np.abs(gu).max() > 0.3  # grooves are steep
    assert np.percentile(err, 99) < 1e-6  # kinks only where the nearest edge switches


def test_height_is_macro_plus_crack(deco: Decoration) -> None:
    u, v = grid(300.0, 310.0, 500.0, 510.0, 0.05)
    np.testing.assert_allclose(
        deco.height(u, v), deco.macro_height(u, v) + deco.crack_height(u, v)[0]
    )


def test_lacquer_panels_flat_but_strongly_textured(deco: Decoration) -> None:
    for p in deco.layout.panels:
        u, v = grid(p.u0 + 20.0, p.u1 - 20.0, p.v0 + 20.0, p.v1 - 20.0, 1.0)
        assert np.ptp(deco.macro_height(u, v)) < 0.2
        m = deco.materials(u, v)
        assert np.all(m.finish == FINISH_INDEX["lacquer"])
        lab = mixture_lab(m.weights.astype(np.float64), deco.pigments)
        chroma = np.hypot(lab[:, 1], lab[:, 2])
        assert lab[:, 0].std() > 10.0 or chroma.std() > 10.0


def test_materials_weights_and_finish_regions(deco: Decoration) -> None:
    rng = np.random.default_rng(3)
    u, v = rng.uniform(0.0, 1200.0, 200000), rng.uniform(0.0, 1000.0, 200000)
    m = deco.materials(u, v)
    assert m.weights.shape == (u.size, len(deco.pigments)) and m.weights.dtype == np.float32
    assert m.finish.dtype == np.uint8 and m.finish.max() < len(deco.finishes)
    assert m.weights.min() >= 0.0
    np.testing.assert_allclose(m.weights.sum(axis=1), 1.0, atol=1e-5)
    band = deco.layout.bands[0].contains(u, v)
    assert band.sum() > 1000 and np.all(m.finish[band] == FINISH_INDEX["matte"])
    frame = inset_distance(u, v, deco.layout.section) < 50.0
    assert np.mean(m.finish[frame] == FINISH_INDEX["gilt"]) > 0.85  # a little worn gilding
    shaft = (np.abs(u - deco.layout.pilaster_u) < 25.0) & (v > 100.0) & (v < 900.0)
    assert np.mean(m.finish[shaft] == FINISH_INDEX["gilt"]) > 0.85


def test_deterministic_and_inputs_untouched(deco: Decoration) -> None:
    rng = np.random.default_rng(4)
    u, v = rng.uniform(0.0, 1200.0, 50000), rng.uniform(0.0, 1000.0, 50000)
    u0, v0 = u.copy(), v.copy()
    twin, other = Decoration.demo_cabinet(3), Decoration.demo_cabinet(5)
    np.testing.assert_array_equal(deco.macro_height(u, v), twin.macro_height(u, v))
    np.testing.assert_array_equal(deco.crack_height(u, v)[0], twin.crack_height(u, v)[0])
    np.testing.assert_array_equal(deco.materials(u, v).weights, twin.materials(u, v).weights)
    assert not np.array_equal(deco.materials(u, v).weights, other.materials(u, v).weights)
    assert not np.array_equal(deco.crack_height(u, v)[0], other.crack_height(u, v)[0])
    np.testing.assert_array_equal(u, u0)
    np.testing.assert_array_equal(v, v0)


def test_element_gating_is_seamless(deco: Decoration) -> None:
    """Elements are evaluated only near their boxes; everywhere-evaluation agrees to 1e-9 mm."""
    rng = np.random.default_rng(5)
    u, v = rng.uniform(-5.0, 1205.0, 200000), rng.uniform(-5.0, 1005.0, 200000)
    everywhere = deco.waviness.height(u, v) + sum(e.height(u, v) for e in deco.elements)
    assert np.abs(deco.macro_height(u, v) - everywhere).max() < 1e-9
