"""The compiled shading and noise loops agree with their closed forms."""

from __future__ import annotations

import numpy as np

from cell.sim.render.kernels import (
    FACING_NEEDS_RAY,
    FACING_SAFE,
    FACING_UNSEEN,
    _normal_pair,
    shade_source,
)
from cell.sim.render.shading import beckmann_specular


def test_shade_source_is_lambert_plus_beckmann() -> None:
    rng = np.random.default_rng(11)
    n = 2000
    points = np.column_stack(
        [rng.uniform(-100, 100, n), rng.uniform(-100, 100, n), np.zeros(n)]
    ).astype(np.float32)
    tilt = rng.normal(0, 0.3, (n, 2))
    normals = np.column_stack([tilt, np.ones(n)])
    normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).astype(np.float32)
    camera, light = np.array([200.0, 0.0, 500.0]), np.array([-150.0, 50.0, 480.0])
    to_view = (camera - points) / np.linalg.norm(camera - points, axis=1, keepdims=True)
    channel = rng.integers(0, 3, n).astype(np.int8)
    weights = rng.dirichlet(np.ones(3), n).astype(np.float32)
    finish = rng.integers(0, 2, n).astype(np.uint8)
    diffuse_table = rng.uniform(0.2, 3.0, (3, 3)).astype(np.float32)
    f0_table = np.array([[0.0, 0.2], [0.0, 0.25], [0.0, 0.22]], dtype=np.float32)
    white = np.array([5.0, 5.5, 5.2], dtype=np.float32)
    glossy = finish == 1
    scale, roughness = np.float32(1e5), np.full(n, 0.15, dtype=np.float32)
    out, state = np.empty(n, np.float32), np.empty(n, np.uint8)
    safe = np.zeros(n, dtype=bool)
    axis = np.array([0.2, 0.0, -1.0], dtype=np.float32) / np.linalg.norm([0.2, 0.0, -1.0])
    shade_source(
        points,
        normals,
        to_view.astype(np.float32),
        channel,
        weights,
        finish,
        diffuse_table,
        f0_table,
        white,
        np.ones(n, np.float32),
        glossy,
        roughness,
        safe,
        np.array([0, 0, 1], np.float32),
        light.astype(np.float32),
        axis,
        np.float32(1.0),
        scale,
        out,
        state,
    )
    offset = light - points
    distance = np.linalg.norm(offset, axis=1)
    to_light = offset / distance[:, None]
    cos_i = np.einsum("ij,ij->i", normals, to_light)
    emission = np.clip(-to_light @ axis, 0, None)
    diffuse = np.einsum("ij,ij->i", weights, diffuse_table[channel])
    lobe, schlick = beckmann_specular(
        normals.astype(float), to_light, to_view, cos_i, roughness.astype(float)
    )
    f0 = f0_table[channel, finish]
    specular = np.where(glossy, lobe * (f0 + schlick * (white[channel] - f0)), 0.0)
    expected = np.where(
        cos_i > 0,
        scale / distance**2 * np.clip(cos_i, 0, None) * emission * (diffuse + specular),
        0.0,
    )
    np.testing.assert_allclose(out, expected, rtol=2e-4, atol=1e-3)
    assert set(np.unique(state)) <= {FACING_UNSEEN, FACING_NEEDS_RAY, FACING_SAFE}
    assert ((state == FACING_UNSEEN) == (cos_i <= 0)).all()


def test_counter_based_noise_is_standard_normal() -> None:
    key = np.uint64(20261213)
    draws = np.array([_normal_pair(key, i) for i in range(40000)]).ravel()
    assert abs(draws.mean()) < 0.02 and abs(draws.std() - 1.0) < 0.02
    assert abs(np.mean(np.abs(draws) > 2.0) - 0.0455) < 0.004
    other = np.array([_normal_pair(np.uint64(7), i) for i in range(40000)]).ravel()
    assert abs(np.corrcoef(draws, other)[0, 1]) < 0.02
