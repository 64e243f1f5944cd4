"""Shading of every camera pixel by every source: Lambertian pigment layer plus a Beckmann
specular lobe with Schlick's Fresnel term, inverse-square fall-off, emission profile and
shadows. Inter-reflections are not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from cell.sim.render.kernels import FACING_NEEDS_RAY, FACING_UNSEEN, shade_source
from cell.sim.render.radiometry import SourceSpec, response_table
from cell.sim.render.scene import Hits, SceneSnapshot
from cell.sim.room.surfaces import ShadowSafe


@dataclass(frozen=True)
class PlacedSource:
    """A source in the room for one pose: position (3,), unit axis (3,), mm."""

    spec: SourceSpec
    position: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class SurfaceGroup:
    """The hits on one surface and what does not depend on the source."""

    rows: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    to_view: np.ndarray
    channel: np.ndarray
    weights: np.ndarray
    finish: np.ndarray
    glossy: np.ndarray
    diffuse_scale: np.ndarray
    roughness: np.ndarray
    safe: np.ndarray
    plane_normal: np.ndarray
    pigments: np.ndarray
    finish_reflectance: np.ndarray


def _group(
    snapshot: SceneSnapshot,
    hits: Hits,
    index: int,
    channel: np.ndarray,
    camera_centre: np.ndarray,
    pixel_angle: float,
) -> SurfaceGroup:
    rows = np.flatnonzero(hits.surface == index)
    prepared = snapshot.prepared[index]
    surface = prepared.surface
    points = hits.points[rows]
    to_view = (camera_centre - points).astype(np.float32)
    to_view /= np.linalg.norm(to_view, axis=1, keepdims=True)
    facing = np.abs(np.einsum("ij,ij->i", hits.normals[rows], to_view))
    footprint = hits.t[rows] * pixel_angle / np.maximum(facing, 0.3)
    material = surface.materials(points, footprint)
    finishes = surface.finishes
    shiny = np.array([f.specular_reflectance.max() > 0 for f in finishes])
    use_safe = prepared.shadow_safe is not None and snapshot.only_local_occluders
    # use_safe implies shadow_safe is not None.
    safe = (
        cast(ShadowSafe, prepared.shadow_safe)(points)
        if use_safe
        else np.zeros(len(rows), dtype=bool)
    )
    plane_normal = prepared.plane_normal if prepared.plane_normal is not None else np.zeros(3)
    return SurfaceGroup(
        rows,
        points.astype(np.float32),
        hits.normals[rows].astype(np.float32),
        to_view,
        channel[rows],
        material.weights.astype(np.float32),
        material.finish,
        shiny[material.finish],
        np.array([f.diffuse_scale for f in finishes], dtype=np.float32)[material.finish],
        np.array([f.roughness for f in finishes], dtype=np.float32)[material.finish],
        safe,
        plane_normal.astype(np.float32),
        np.stack([p.reflectance for p in surface.pigments]),
        np.stack([f.specular_reflectance for f in finishes]),
    )


class ViewShader:
    """Shades the pixels of one camera view; ``channel`` (n,) int8 is each pixel's Bayer
    channel, ``pixel_angle`` the angle (rad) one pixel subtends.

    The result for each source is the photo-electrons per millisecond each pixel collects (in
    its own Bayer channel) when the source is fully on; frames are then sums of these maps.
    The per-pixel work is the compiled loop :func:`cell.sim.render.kernels.shade_source`;
    shadow rays are cast only where a surface cannot rule a shadow out.
    """

    def __init__(
        self,
        snapshot: SceneSnapshot,
        hits: Hits,
        channel: np.ndarray,
        camera_centre: np.ndarray,
        sensitivities: np.ndarray,
        pixel_angle: float,
    ) -> None:
        self.snapshot, self.n, self.sensitivities = snapshot, len(hits.surface), sensitivities
        present = np.unique(hits.surface[hits.surface >= 0])
        self.groups = [
            _group(snapshot, hits, int(i), channel, camera_centre, pixel_angle) for i in present
        ]

    def _table(self, spectrum: np.ndarray, reflectances: np.ndarray) -> np.ndarray:
        return response_table(spectrum, reflectances, self.sensitivities).astype(np.float32)

    def ambient(self, spec: SourceSpec) -> np.ndarray:
        """Electrons per ms (n,) float32 from the room's diffuse ambient light."""
        out = np.zeros(self.n, dtype=np.float32)
        for g in self.groups:
            table = self._table(spec.spectrum, g.pigments)
            diffuse = np.einsum("ij,ij->i", g.weights, table[g.channel])
            out[g.rows] = spec.reference_e_per_ms * g.diffuse_scale * diffuse
        return out

    def source(self, source: PlacedSource) -> tuple[np.ndarray, np.ndarray]:
        """Electrons per ms (n,) float32 from ``source``, and the (n,) bool mask it lights."""
        out, lit = np.zeros(self.n, dtype=np.float32), np.zeros(self.n, dtype=bool)
        for g in self.groups:
            out[g.rows], lit[g.rows] = self._lit(g, source)
        return out, lit

    def _lit(self, g: SurfaceGroup, source: PlacedSource) -> tuple[np.ndarray, np.ndarray]:
        spectrum = source.spec.spectrum
        white = self._table(spectrum, np.ones((1, spectrum.size)))[:, 0]
        out = np.empty(len(g.rows), dtype=np.float32)
        state = np.empty(len(g.rows), dtype=np.uint8)
        shade_source(
            g.points,
            g.normals,
            g.to_view,
            g.channel,
            g.weights,
            g.finish,
            self._table(spectrum, g.pigments),
            self._table(spectrum, g.finish_reflectance),
            white,
            g.diffuse_scale,
            g.glossy,
            g.roughness,
            g.safe,
            g.plane_normal,
            source.position.astype(np.float32),
            source.axis.astype(np.float32),
            np.float32(source.spec.emission_exponent),
            np.float32(source.spec.reference_e_per_ms * source.spec.reference_distance_mm**2),
            out,
            state,
        )
        rows = np.flatnonzero(state == FACING_NEEDS_RAY)
        lit = state != FACING_UNSEEN
        if rows.size:
            blocked = rows[self.snapshot.occluded(g.points, g.normals, rows, source.position)]
            out[blocked] = 0.0
            lit[blocked] = False
        return out, lit


def beckmann_specular(
    normals: np.ndarray,
    to_light: np.ndarray,
    to_view: np.ndarray,
    cos_i: np.ndarray,
    roughness: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's lobe in numpy, for tests: ``pi * D / (4 cos_i cos_o)`` (n,) (relative to a
    Lambertian's 1/pi) and Schlick's ``(1 - cos_d)^5`` (n,), without the cut-off."""
    half = to_light + to_view
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    cos_h = np.clip(np.einsum("ij,ij->i", normals, half), 1e-6, 1.0)
    cos_o = np.clip(np.einsum("ij,ij->i", normals, to_view), 0.05, 1.0)
    alpha2 = roughness**2
    lobe = np.exp(-(1.0 - cos_h**2) / cos_h**2 / alpha2) / (np.pi * alpha2 * cos_h**4)
    cos_d = np.clip(np.einsum("ij,ij->i", to_light, half), 0.0, 1.0)
    return np.pi * lobe / (4.0 * np.maximum(cos_i, 1e-6) * cos_o), (1.0 - cos_d) ** 5
