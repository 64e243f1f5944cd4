"""Ray casting in the virtual room for one head pose (Open3D's RaycastingScene, Embree).

A :class:`SceneSnapshot` holds the triangles of everything the head can see from one pose;
:meth:`SceneSnapshot.cast` finds exact surface points along rays and
:meth:`SceneSnapshot.occluded` tests shadow rays.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from cell.sim.render.kernels import shadow_rays
from cell.sim.room.surfaces import Prepared, Surface, ViewRays

RECAST_LIMIT = 3
RECAST_STEP_MM = 0.05
PREPARED_CACHE_SIZE = 8
"""Prepared meshes kept for re-use: placing an artefact before a head that stays put (the
verification) re-renders the room without re-meshing the relief behind it."""
_prepared_cache: OrderedDict[tuple, tuple[Surface, Prepared | None]] = OrderedDict()
SHADOW_OFFSET_MM = 0.15
"""Shadow rays start this far off the surface (the meshes are good to a few hundredths of a
millimetre along the normal; cracks cast no shadow at that scale)."""


def _rays_digest(view_rays: ViewRays) -> bytes:
    """A fingerprint of the view's rays (a sparse sample: any change of pose changes all)."""
    h = hashlib.blake2b(digest_size=16)
    for array in (view_rays.origins, view_rays.directions):
        h.update(str(array.shape).encode())
        h.update(np.ascontiguousarray(array[:: max(1, len(array) // 4096)]).tobytes())
    return h.digest()


def _prepare(
    surface: Surface, view_rays: ViewRays, digest: bytes, detail_mm: float
) -> Prepared | None:
    key = (id(surface), digest, detail_mm)
    cached = _prepared_cache.get(key)
    if cached is not None and cached[0] is surface:
        _prepared_cache.move_to_end(key)
        return cached[1]
    prepared = surface.prepare(view_rays, detail_mm=detail_mm)
    _prepared_cache[key] = (surface, prepared)
    while len(_prepared_cache) > PREPARED_CACHE_SIZE:
        _prepared_cache.popitem(last=False)
    return prepared


@dataclass(frozen=True)
class Hits:
    """Per ray: ``surface`` (n,) int16 index into the snapshot's surfaces (-1: nothing),
    ``points`` (n, 3) float64 room frame, ``normals`` (n, 3) float32 unit, ``t`` (n,) mm."""

    surface: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    t: np.ndarray


class SceneSnapshot:
    """The room's surfaces prepared for one view."""

    def __init__(
        self, surfaces: Sequence[Surface], view_rays: ViewRays, *, detail_mm: float
    ) -> None:
        digest = _rays_digest(view_rays)
        prepared = [_prepare(s, view_rays, digest, detail_mm) for s in surfaces]
        self.prepared: list[Prepared] = [p for p in prepared if p is not None]
        self.surfaces: list[Surface] = [p.surface for p in self.prepared]
        self._scene = o3d.t.geometry.RaycastingScene()
        self._geometry_to_index: dict[int, int] = {}
        for index, item in enumerate(self.prepared):
            geometry = self._scene.add_triangles(
                o3d.core.Tensor(item.vertices),  # type: ignore[call-overload]  # open3d stubs: no dtype/device defaults
                o3d.core.Tensor(item.faces),  # type: ignore[call-overload]  # open3d stubs: no dtype/device defaults
            )
            self._geometry_to_index[int(geometry)] = index

    @property
    def triangle_count(self) -> int:
        return sum(len(p.faces) for p in self.prepared)

    def cast(self, origin: np.ndarray, directions: np.ndarray) -> Hits:
        """Exact first hits of rays from ``origin`` (3,) along unit ``directions`` (n, 3).

        Where a mesh is met but its exact surface is not (at a silhouette), the ray goes on
        from just beyond the mesh hit, up to RECAST_LIMIT times.
        """
        n = len(directions)
        surface = np.full(n, -1, dtype=np.int16)
        t = np.full(n, np.nan)
        normals = np.zeros((n, 3), dtype=np.float32)
        start = np.zeros(n)
        pending = np.arange(n)
        for _ in range(RECAST_LIMIT):
            t_mesh, geometry = self._mesh_hits(origin, directions, pending, start[pending])
            missed = []
            for geometry_id, index in self._geometry_to_index.items():
                chosen = (geometry == geometry_id) & np.isfinite(t_mesh)
                rows = pending[chosen]
                if rows.size:
                    t_rows, n_rows = self.prepared[index].refine(
                        origin, directions[rows], t_mesh[chosen]
                    )
                    ok = np.isfinite(t_rows)
                    t[rows[ok]], normals[rows[ok]], surface[rows[ok]] = (
                        t_rows[ok],
                        n_rows[ok],
                        index,
                    )
                    start[rows[~ok]] = t_mesh[chosen][~ok] + RECAST_STEP_MM
                    missed.append(rows[~ok])
            pending = np.concatenate(missed) if missed else np.zeros(0, dtype=np.intp)
            if pending.size == 0:
                break
        points = origin + np.nan_to_num(t)[:, None] * directions
        return Hits(surface, points, normals, t)

    def _mesh_hits(
        self, origin: np.ndarray, directions: np.ndarray, rows: np.ndarray, start: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mesh ray parameters from ``origin`` and geometry ids of rays ``rows`` starting at
        ``start``."""
        rays = np.empty((len(rows), 6), dtype=np.float32)
        rays[:, :3] = origin + start[:, None] * directions[rows]
        rays[:, 3:] = directions[rows]
        answer = self._scene.cast_rays(o3d.core.Tensor(rays))  # type: ignore[call-overload]  # open3d stubs: no dtype/device defaults
        return start + answer["t_hit"].numpy().astype(np.float64), answer["geometry_ids"].numpy()

    @property
    def only_local_occluders(self) -> bool:
        """True when every surface can rule out shadows near itself (no free objects)."""
        return all(p.shadow_safe is not None for p in self.prepared)

    def occluded(
        self, points: np.ndarray, normals: np.ndarray, rows: np.ndarray, target: np.ndarray
    ) -> np.ndarray:
        """(len(rows),) bool: is the segment from each point ``rows`` to ``target`` (3,) blocked?

        points, normals (n, 3) float32, room frame."""
        rays = np.empty((len(rows), 6), dtype=np.float32)
        shadow_rays(
            points, normals, rows, target.astype(np.float32), np.float32(SHADOW_OFFSET_MM), rays
        )
        blocked = self._scene.test_occlusions(
            o3d.core.Tensor(rays),  # type: ignore[call-overload]  # open3d stubs: no dtype/device defaults
            tnear=0.0,
            tfar=0.999,
        )
        return blocked.numpy().astype(bool)
