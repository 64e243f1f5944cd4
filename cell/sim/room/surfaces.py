"""Surfaces of the virtual room that rays can hit: plain walls and decorated sections.

Every surface gives triangles for Open3D's ray casting (an approximation good to a fraction
of a millimetre), refines a mesh hit onto its exact surface, and says what it is made of.
Points and directions are room frame, mm, float64.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cell.sim.decoration.wall_section import MaterialSample
from cell.sim.room.pigments import Finish, Pigment, historic_finishes, historic_pigments

Region = tuple[float, float, float, float]
"""(u0, u1, v0, v1) in a surface's own plane coordinates, mm."""
MAX_VIEW_DISTANCE_MM = 5000.0
SHADOW_REACH_MM = 30.0
"""How far from itself relief up to 15 mm high can shadow a source more than 30 deg above the
wall (30 mm x tan 30 deg > 15 mm)."""


@dataclass(frozen=True)
class ViewRays:
    """A sparse grid of the cameras' rays: ``origins`` and unit ``directions`` (p, 3), room."""

    origins: np.ndarray
    directions: np.ndarray


Refiner = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
ShadowSafe = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Prepared:
    """A surface made ready for one view.

    ``vertices`` (m, 3) float32 and ``faces`` (k, 3) uint32, room frame, for ray casting;
    ``refine(origin, directions, t)`` turns mesh hits ``t`` (n,) of rays from ``origin`` (3,)
    into exact ray parameters (n,) and unit normals (n, 3) (NaN where the ray misses).
    ``shadow_safe(points)`` (n,) bool marks points that nothing but other surfaces' far
    objects can shadow from a source more than 30 deg above ``plane_normal`` (3,); shadow
    rays are cast only for the rest (None: cast for all).
    """

    surface: Surface
    vertices: np.ndarray
    faces: np.ndarray
    refine: Refiner
    shadow_safe: ShadowSafe | None = None
    plane_normal: np.ndarray | None = None


class Surface(abc.ABC):
    """Something in the room a ray can hit."""

    name: str
    pigments: tuple[Pigment, ...]
    finishes: tuple[Finish, ...]

    @abc.abstractmethod
    def prepare(self, view_rays: ViewRays, *, detail_mm: float) -> Prepared | None:
        """Triangles and refinement for what ``view_rays`` (a sparse grid of the cameras'
        rays) can see, with features down to ``detail_mm``; None if out of view."""

    @abc.abstractmethod
    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        """Pigment weights and finishes at surface points (n, 3).

        ``footprint_mm`` (n,): the camera pixel's size on the surface there; surfaces with
        sharp print average their texture over it (pixel area plus lens blur)."""

    @abc.abstractmethod
    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (n,) of points (n, 3) from the exact surface, positive in front
        (first order in the distance; for scoring)."""


class PlanarPatch(Surface):
    """A rectangle of a plane with a frame ``T_room_plane`` (x = u, y = v, z = normal)."""

    def __init__(self, name: str, T_room_plane: np.ndarray, size_mm: tuple[float, float]) -> None:
        self.name = name
        self.T_room_plane = np.asarray(T_room_plane, dtype=np.float64)
        self.size_mm = size_mm
        self.R = self.T_room_plane[:3, :3]
        self.origin = self.T_room_plane[:3, 3]

    @property
    def normal(self) -> np.ndarray:
        return self.R[:, 2]

    def to_plane(self, points: np.ndarray) -> np.ndarray:
        """Plane coordinates (n, 3) (u, v, w) of room points (n, 3)."""
        return (np.asarray(points, dtype=np.float64) - self.origin) @ self.R

    def to_room(self, local: np.ndarray) -> np.ndarray:
        return local @ self.R.T + self.origin

    def plane_hits(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Ray parameters (n,) of the plane w = 0 (inf where parallel or behind)."""
        denom = directions @ self.normal
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.sum((self.origin - origins) * self.normal, axis=-1) / denom
        return np.where((np.abs(denom) > 1e-12) & (t > 0), t, np.inf)

    def region(self, view_rays: ViewRays, margin_mm: float) -> Region | None:
        """The part of the rectangle where the rays meet its plane (plus a margin), or None."""
        t = self.plane_hits(view_rays.origins, view_rays.directions)
        ok = t < MAX_VIEW_DISTANCE_MM
        if not ok.any():
            return None
        local = self.to_plane(view_rays.origins[ok] + t[ok, None] * view_rays.directions[ok])
        u0, v0 = local[:, :2].min(axis=0) - margin_mm
        u1, v1 = local[:, :2].max(axis=0) + margin_mm
        u0, v0, u1, v1 = (
            max(u0, 0.0),
            max(v0, 0.0),
            min(u1, self.size_mm[0]),
            min(v1, self.size_mm[1]),
        )
        return (u0, u1, v0, v1) if u1 > u0 and v1 > v0 else None


def grid_triangles(
    u: np.ndarray, v: np.ndarray, w: np.ndarray, keep: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Local vertices (nu*nv, 3) and faces of the grid w[v_index, u_index]; ``keep`` (nv-1, nu-1)
    selects cells."""
    uu, vv = np.meshgrid(u, v)
    vertices = np.stack([uu.ravel(), vv.ravel(), w.ravel()], axis=1)
    index = np.arange(uu.size, dtype=np.uint32).reshape(uu.shape)
    a, b = index[:-1, :-1], index[:-1, 1:]
    c, d = index[1:, :-1], index[1:, 1:]
    if keep is not None:
        a, b, c, d = a[keep], b[keep], c[keep], d[keep]
    faces = np.concatenate(
        [
            np.stack([a.ravel(), b.ravel(), d.ravel()], 1),
            np.stack([a.ravel(), d.ravel(), c.ravel()], 1),
        ]
    )
    return vertices, faces


class PlainWall(PlanarPatch):
    """An undecorated wall (lead-white ground, matte) with holes where its sections are."""

    def __init__(
        self, name: str, T_room_wall: np.ndarray, size_mm: tuple[float, float], holes: list[Region]
    ) -> None:
        super().__init__(name, T_room_wall, size_mm)
        self.holes = holes
        self.pigments = (historic_pigments()[-1],)
        self.finishes = (historic_finishes()[0],)

    def prepare(self, view_rays: ViewRays, *, detail_mm: float) -> Prepared | None:
        us = np.unique([0.0, self.size_mm[0], *[h[i] for h in self.holes for i in (0, 1)]])
        vs = np.unique([0.0, self.size_mm[1], *[h[i] for h in self.holes for i in (2, 3)]])
        mid_u, mid_v = np.meshgrid((us[:-1] + us[1:]) / 2, (vs[:-1] + vs[1:]) / 2)
        keep = np.ones(mid_u.shape, dtype=bool)
        for u0, u1, v0, v1 in self.holes:
            keep &= ~((mid_u > u0) & (mid_u < u1) & (mid_v > v0) & (mid_v < v1))
        local, faces = grid_triangles(us, vs, np.zeros((len(vs), len(us))), keep)
        return Prepared(
            self,
            self.to_room(local).astype(np.float32),
            faces,
            self._refine,
            self._shadow_safe,
            self.normal,
        )

    def _shadow_safe(self, points: np.ndarray) -> np.ndarray:
        """Far enough from every section's relief."""
        local = self.to_plane(points)
        free = np.ones(len(points), dtype=bool)
        for u0, u1, v0, v1 in self.holes:
            du = np.maximum(np.maximum(u0 - local[:, 0], local[:, 0] - u1), 0.0)
            dv = np.maximum(np.maximum(v0 - local[:, 1], local[:, 1] - v1), 0.0)
            free &= np.hypot(du, dv) > SHADOW_REACH_MM
        return free

    def _refine(
        self, origins: np.ndarray, directions: np.ndarray, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        return self.plane_hits(origins, directions), np.broadcast_to(
            self.normal, (len(t), 3)
        ).copy()

    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        n = len(points)
        return MaterialSample(np.ones((n, 1), dtype=np.float32), np.zeros(n, dtype=np.uint8))

    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        return self.to_plane(points)[:, 2]
