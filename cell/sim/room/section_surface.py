"""A decorated wall section as a ray-traceable surface: mesh hits are refined onto the exact
relief, so rendered points lie within about a micrometre of ``decoration.height``.
"""

from __future__ import annotations

import cv2
import numpy as np

from cell.sim.decoration.wall_section import Decoration, MaterialSample
from cell.sim.render.kernels import relief_newton
from cell.sim.render.raster import sample
from cell.sim.room.relief_mesh import BLOCK, adaptive_mesh
from cell.sim.room.surfaces import SHADOW_REACH_MM, PlanarPatch, Prepared, Region, ViewRays

VIEW_MARGIN_MM = 20.0
"""Relief beyond the footprint that rays at the view's edge can meet (15 mm x tan 30 deg) or that
can shadow it from the cell's sources (all more than 50 deg above the wall: 15 mm x cot 50 deg)."""
MESH_TOLERANCE_MM = 0.03
"""How far the ray-casting mesh may stand off the raster relief: well inside the shadow rays'
0.15 mm start offset (a regular mesh would stand far off on steep carving; hence adaptive)."""
TOLERANCE_MM = 2e-6
RASTER_ITERATIONS = 10
POLISH_SLOPES = (0.05, 1.0)
"""Exact-relief Newton steps for points steeper than these slopes (flatter ones are exact)."""
SHADOW_SAFE_MARGIN_MM = 0.05


class DecoratedSection(PlanarPatch):
    """A wall section whose surface is ``decoration.height(u, v)`` above its plane.

    For each view the macro relief of the part in view is rasterised (0.2-0.4 mm cells) and
    meshed adaptively for Open3D (:mod:`cell.sim.room.relief_mesh`). Mesh hits are moved onto
    the bicubic relief by Newton's method along the ray (compiled,
    :func:`cell.sim.render.kernels.relief_newton`), polished with the exact relief wherever
    the surface is not flat, and the fine craquelure is added exactly.
    """

    def __init__(self, name: str, T_room_section: np.ndarray, decoration: Decoration) -> None:
        super().__init__(name, T_room_section, decoration.size_mm)
        self.decoration = decoration
        self.pigments = decoration.pigments
        self.finishes = decoration.finishes

    def prepare(self, view_rays: ViewRays, *, detail_mm: float) -> Prepared | None:
        region = self.region(view_rays, VIEW_MARGIN_MM)
        if region is None:
            return None
        relief = ReliefRaster(self.decoration, region, float(np.clip(detail_mm, 0.2, 0.4)))
        local, faces = relief.mesh()
        return Prepared(
            self,
            self.to_room(local).astype(np.float32),
            faces,
            lambda o, d, t: self._refine(relief, o, d, t),
            lambda p: relief.locally_highest(self.to_plane(p)),
            self.normal,
        )

    def _refine(
        self, relief: ReliefRaster, origin: np.ndarray, directions: np.ndarray, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        local_origin = (np.asarray(origin, dtype=np.float64) - self.origin) @ self.R
        local_d = directions @ self.R
        t, gradient = relief.raster_newton(local_origin, local_d, t)
        relief.polish(local_origin, local_d, t, gradient)
        relief.add_cracks(local_origin, local_d, t, gradient)
        normals = np.concatenate([-gradient, np.ones((len(t), 1))], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return t, normals @ self.R.T

    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        """The decoration's paint edges are soft (0.2-0.5 mm): sampled at the point."""
        local = self.to_plane(points)
        return self.decoration.materials(local[:, 0], local[:, 1])

    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        """Height above the relief divided by the relief's slope factor (exact to first order)."""
        local = self.to_plane(points)
        u, v = local[:, 0], local[:, 1]
        crack, crack_du, crack_dv = self.decoration.crack_height(u, v)
        du, dv = self.decoration.macro_gradient(u, v)
        gap = local[:, 2] - self.decoration.macro_height(u, v) - crack
        return gap / np.sqrt(1.0 + (du + crack_du) ** 2 + (dv + crack_dv) ** 2)


def _whole_blocks(cells: float) -> int:
    """The cell count rounded up to whole mesh blocks."""
    return int(np.ceil(cells / BLOCK)) * BLOCK


def _newton_step(directions: np.ndarray, gap: np.ndarray, gradient: np.ndarray) -> np.ndarray:
    """The change of t (n,) that closes ``gap`` (w - h) along rays ``directions`` (n, 3)."""
    slope = directions[:, 2] - gradient[:, 0] * directions[:, 0] - gradient[:, 1] * directions[:, 1]
    return np.clip(gap / np.minimum(slope, -1e-6), -2.0, 2.0)


class ReliefRaster:
    """The macro relief of one region on a regular grid, and its local maxima."""

    def __init__(self, decoration: Decoration, region: Region, step_mm: float) -> None:
        u0, u1, v0, v1 = region
        self.decoration, self.u0, self.v0, self.step = decoration, u0, v0, step_mm
        self.u = u0 + step_mm * np.arange(_whole_blocks((u1 - u0) / step_mm) + 1)
        self.v = v0 + step_mm * np.arange(_whole_blocks((v1 - v0) / step_mm) + 1)
        uu, vv = np.meshgrid(self.u, self.v)
        self.height64 = decoration.macro_height(uu.ravel(), vv.ravel()).reshape(uu.shape)
        reach = 2 * int(np.ceil(SHADOW_REACH_MM / step_mm)) + 1
        self.local_max = cv2.dilate(
            self.height64.astype(np.float32), np.ones((reach, reach), np.uint8)
        )

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Local vertices and faces within MESH_TOLERANCE_MM of the relief (adaptive)."""
        return adaptive_mesh(self.u, self.v, self.height64, tolerance_mm=MESH_TOLERANCE_MM)

    def raster_newton(
        self, origin: np.ndarray, directions: np.ndarray, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Ray parameters (n,) on the bicubic relief (NaN where Newton does not converge) and
        the relief gradient there (n, 2)."""
        t = np.array(t, dtype=np.float64)
        gradient = np.zeros((len(t), 2))
        relief_newton(
            origin,
            np.ascontiguousarray(directions),
            t,
            self.height64,
            self.u0,
            self.v0,
            self.step,
            TOLERANCE_MM,
            RASTER_ITERATIONS,
            gradient,
        )
        return t, gradient

    def polish(
        self, origin: np.ndarray, directions: np.ndarray, t: np.ndarray, gradient: np.ndarray
    ) -> None:
        """In place: Newton steps on the exact macro relief where the surface is not flat."""
        rows = np.flatnonzero(np.isfinite(t))
        for slope in POLISH_SLOPES:
            rows = rows[np.hypot(gradient[rows, 0], gradient[rows, 1]) > slope]
            if rows.size == 0:
                return
            points = origin + t[rows, None] * directions[rows]
            gap = points[:, 2] - self.decoration.macro_height(points[:, 0], points[:, 1])
            t[rows] -= _newton_step(directions[rows], gap, gradient[rows])

    def add_cracks(
        self, origin: np.ndarray, directions: np.ndarray, t: np.ndarray, gradient: np.ndarray
    ) -> None:
        """In place: two Newton steps from the macro relief onto relief plus craquelure (the
        macro relief taken as locally flat: cracks lie on the flat panels); adds its gradient."""
        rows = np.flatnonzero(np.isfinite(t))
        points = origin + t[rows, None] * directions[rows]
        depth, du, dv = self.decoration.crack_height(points[:, 0], points[:, 1])
        cracked = depth != 0
        rows, depth, du, dv = rows[cracked], depth[cracked], du[cracked], dv[cracked]
        if rows.size == 0:
            return
        d = directions[rows]
        macro_slope = d[:, 2] - gradient[rows, 0] * d[:, 0] - gradient[rows, 1] * d[:, 1]
        first = np.clip(
            depth / np.minimum(macro_slope - du * d[:, 0] - dv * d[:, 1], -1e-6), -1.0, 1.0
        )
        t[rows] += first
        points = origin + t[rows, None] * d
        depth, du, dv = self.decoration.crack_height(points[:, 0], points[:, 1])
        gap = first * macro_slope - depth
        t[rows] -= np.clip(
            gap / np.minimum(macro_slope - du * d[:, 0] - dv * d[:, 1], -1e-6), -1.0, 1.0
        )
        gradient[rows, 0] += du
        gradient[rows, 1] += dv

    def locally_highest(self, local: np.ndarray) -> np.ndarray:
        """(n,) bool: nothing within SHADOW_REACH_MM stands more than 0.05 mm above the point."""
        x, y = (local[:, 0] - self.u0) / self.step, (local[:, 1] - self.v0) / self.step
        return sample(self.local_max, x, y, cubic=False) < local[:, 2] + SHADOW_SAFE_MARGIN_MM
