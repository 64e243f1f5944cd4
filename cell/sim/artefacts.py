"""Physical twins of the calibration artefacts, placed in the virtual room on request: exact
spheres and boxes (plates, printed boards, colour charts) of the specifications processing uses.
"""

from __future__ import annotations

from typing import cast

import cv2
import numpy as np
import trimesh

from cell.calibrate.artefacts import BallBarSpec, CharucoSpec, PatchChartSpec, PlaneSpec, SphereSpec
from cell.sim.decoration.wall_section import MaterialSample
from cell.sim.render.projection import CAMERA_PSF_PX
from cell.sim.render.raster import sample
from cell.sim.room.pigments import Finish, Pigment, historic_finishes
from cell.sim.room.spectral import WAVELENGTHS_NM
from cell.sim.room.surfaces import Prepared, Surface, ViewRays

PRINT_MM_PER_PX = 0.05


def flat_pigment(name: str, reflectance: float) -> Pigment:
    """A spectrally flat pigment (ceramic, print ink)."""
    return Pigment(name, np.full(WAVELENGTHS_NM.size, reflectance), "spectrally flat")


MATTE: tuple[Finish, ...] = (historic_finishes()[0],)


class ArtefactSurface(Surface):
    """An artefact with pose ``T_room_artefact`` (4, 4), mm, matte ceramic or matte print.

    Artefacts are free-standing (their :class:`Prepared` has no ``shadow_safe``): while one is
    in the room, every shadow ray is cast.
    """

    finishes = MATTE

    def __init__(self, name: str, T_room_artefact: np.ndarray) -> None:
        self.name = name
        self.T = np.asarray(T_room_artefact, dtype=np.float64)
        self.T_inv = np.linalg.inv(self.T)

    def to_local(self, points: np.ndarray) -> np.ndarray:
        return np.asarray(points) @ self.T_inv[:3, :3].T + self.T_inv[:3, 3]

    def _prepared(self, mesh: trimesh.Trimesh) -> Prepared:
        vertices = mesh.vertices @ self.T[:3, :3].T + self.T[:3, 3]
        return Prepared(
            self, vertices.astype(np.float32), np.asarray(mesh.faces, dtype=np.uint32), self._refine
        )

    def _refine(
        self, origin: np.ndarray, directions: np.ndarray, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        o = self.T_inv[:3, :3] @ np.asarray(origin, dtype=np.float64) + self.T_inv[:3, 3]
        d = directions @ self.T_inv[:3, :3].T
        t_exact, normals = self.intersect(o, d)
        return t_exact, normals @ self.T[:3, :3].T

    def intersect(
        self, origin: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact first hits (n,) (NaN: miss) and normals (n, 3), artefact frame."""
        raise NotImplementedError

    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        n = len(points)
        return MaterialSample(np.ones((n, 1), dtype=np.float32), np.zeros(n, dtype=np.uint8))


class SphereSet(ArtefactSurface):
    """Matte ceramic spheres of one diameter with centres (k, 3) in the artefact frame."""

    def __init__(
        self, name: str, T_room_artefact: np.ndarray, centres: np.ndarray, diameter_mm: float
    ) -> None:
        super().__init__(name, T_room_artefact)
        self.centres, self.radius = np.atleast_2d(centres).astype(float), diameter_mm / 2
        self.pigments = (flat_pigment("matte grey ceramic", 0.55),)

    def prepare(self, view_rays: ViewRays, *, detail_mm: float) -> Prepared:
        ball = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
        ball.vertices *= self.radius * 1.001  # circumscribed: the mesh is met before the sphere
        meshes = [ball.copy().apply_translation(c) for c in self.centres]
        return self._prepared(cast(trimesh.Trimesh, trimesh.util.concatenate(meshes)))

    def intersect(
        self, origin: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        best, normals = np.full(len(directions), np.nan), np.zeros((len(directions), 3))
        directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        for centre in self.centres:
            oc = origin - centre
            b = directions @ oc
            miss = (
                oc - b[:, None] * directions
            )  # centre to the ray's closest point: no cancellation
            disc = self.radius**2 - np.einsum("ij,ij->i", miss, miss)
            with np.errstate(invalid="ignore"):
                t = -b - np.sqrt(disc)
            closer = (disc >= 0) & (t > 0) & ~(t >= best)
            best[closer] = t[closer]
            normals[closer] = (origin + t[closer, None] * directions[closer] - centre) / self.radius
        return best, normals

    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        local = self.to_local(points)
        return (
            np.min(np.linalg.norm(local[:, None, :] - self.centres[None], axis=2), axis=1)
            - self.radius
        )


class Plate(ArtefactSurface):
    """A box ``size_mm`` (x, y) by ``thickness_mm``: front face z = 0 spanning
    ``x0..x0 + sx``, ``y0..y0 + sy`` of the artefact frame, the body behind it (z > 0).

    The front face looks along -z (OpenCV's board convention, see cell/calibrate/artefacts.py)
    and carries any print.
    """

    def __init__(
        self,
        name: str,
        T_room_artefact: np.ndarray,
        corner_mm: tuple[float, float],
        size_mm: tuple[float, float],
        thickness_mm: float,
    ) -> None:
        super().__init__(name, T_room_artefact)
        self.low = np.array([corner_mm[0], corner_mm[1], 0.0])
        self.high = np.array([corner_mm[0] + size_mm[0], corner_mm[1] + size_mm[1], thickness_mm])
        self.pigments = (flat_pigment("matte white ceramic", 0.80),)

    def prepare(self, view_rays: ViewRays, *, detail_mm: float) -> Prepared:
        box = trimesh.creation.box(extents=(self.high - self.low) * 1.0001)
        box.apply_translation((self.low + self.high) / 2)
        return self._prepared(box)

    def intersect(
        self, origin: np.ndarray, directions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Slab method: entry parameter and the normal of the face entered."""
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (self.low - origin) / directions
            t2 = (self.high - origin) / directions
        near, far = np.fmin(t1, t2), np.fmax(t1, t2)
        entry, axis = near.max(axis=1), near.argmax(axis=1)
        hit = (entry <= far.min(axis=1)) & (entry > 0)
        normals = np.zeros((len(directions), 3))
        normals[np.arange(len(directions)), axis] = -np.sign(
            directions[np.arange(len(directions)), axis]
        )
        return np.where(hit, entry, np.nan), normals

    def surface_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance in front of the front face (positive towards a viewer facing it)."""
        return -self.to_local(points)[:, 2]


class PrintedPlate(Plate):
    """A plate whose front face carries a two-ink print ``image`` (h, w) float32 in [0, 1]
    (1 = white), ``PRINT_MM_PER_PX`` per pixel from the plate corner.

    The print is seen through the camera: averaged over the pixel's footprint and the lens
    blur (a Gaussian of sigma = CAMERA_PSF_PX x footprint), from a Gaussian pyramid.
    Without this, sharp print edges would be point-sampled and land on whole pixels.
    """

    def __init__(
        self,
        name: str,
        T_room_artefact: np.ndarray,
        size_mm: tuple[float, float],
        thickness_mm: float,
        image: np.ndarray,
    ) -> None:
        super().__init__(name, T_room_artefact, (0.0, 0.0), size_mm, thickness_mm)
        self.pyramid: list[np.ndarray] = [image.astype(np.float32)]
        while min(self.pyramid[-1].shape) > 16:
            self.pyramid.append(cv2.pyrDown(self.pyramid[-1]))
        self.pigments = (
            flat_pigment("matte white print", 0.85),
            flat_pigment("matte black ink", 0.035),
        )

    def _print(
        self, x_mm: np.ndarray, y_mm: np.ndarray, footprint_mm: np.ndarray | None
    ) -> np.ndarray:
        """White fraction (n,) at print coordinates, averaged over the footprint."""
        sigma = CAMERA_PSF_PX * (footprint_mm if footprint_mm is not None else np.zeros_like(x_mm))
        level = np.clip(
            np.log2(np.maximum(sigma, 1e-9) / (0.5 * PRINT_MM_PER_PX)), 0, len(self.pyramid) - 1.001
        )
        low = np.floor(level).astype(int)
        out = np.empty(len(x_mm), dtype=np.float32)
        for k in np.unique(low):
            rows = np.flatnonzero(low == k)
            a, b = (
                self._level(k, x_mm[rows], y_mm[rows]),
                self._level(k + 1, x_mm[rows], y_mm[rows]),
            )
            frac = (level[rows] - k).astype(np.float32)
            out[rows] = a * (1 - frac) + b * frac
        return out

    def _level(self, k: int, x_mm: np.ndarray, y_mm: np.ndarray) -> np.ndarray:
        """Pyramid level k; cv2.pyrDown centres its pixel i on pixel 2i of the level below."""
        scale = 1.0 / (PRINT_MM_PER_PX * 2**k)
        offset = 0.5 / 2**k
        return sample(self.pyramid[k], x_mm * scale - offset, y_mm * scale - offset, cubic=False)

    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        local = self.to_local(points)
        white = self._print(local[:, 0], local[:, 1], footprint_mm)
        white = np.where(local[:, 2] < 0.01, white, 1.0)
        weights = np.stack([white, 1.0 - white], axis=1).astype(np.float32)
        return MaterialSample(weights, np.zeros(len(points), dtype=np.uint8))


def charuco_board(T_room_board: np.ndarray, spec: CharucoSpec = CharucoSpec()) -> PrintedPlate:
    """The ChArUco board of ``spec`` at ``T_room_board`` (its OpenCV board frame)."""
    width, height = spec.size_mm
    pixels = (round(width / PRINT_MM_PER_PX), round(height / PRINT_MM_PER_PX))
    image = (
        spec.board().generateImage(pixels, marginSize=0, borderBits=1).astype(np.float32) / 255.0
    )
    return PrintedPlate("charuco", T_room_board, (width, height), spec.thickness_mm, image)


class PatchChart(Plate):
    """A colour chart of ``spec``: each patch its reference spectrum, a black surround."""

    def __init__(self, T_room_chart: np.ndarray, spec: PatchChartSpec) -> None:
        super().__init__(spec.name, T_room_chart, (0.0, 0.0), spec.size_mm, 3.0)
        self.spec = spec
        self.pigments = (flat_pigment("black surround", 0.03),) + tuple(
            Pigment(name, spectrum, spec.name)
            for name, spectrum in zip(spec.names, spec.spectra, strict=True)
        )

    def materials(
        self, points: np.ndarray, footprint_mm: np.ndarray | None = None
    ) -> MaterialSample:
        local = self.to_local(points)
        pitch = self.spec.patch_mm + self.spec.gap_mm
        gx, gy = (
            (local[:, 0] - self.spec.border_mm) / pitch,
            (local[:, 1] - self.spec.border_mm) / pitch,
        )
        column, row = np.floor(gx).astype(int), np.floor(gy).astype(int)
        inside = ((gx - column) * pitch <= self.spec.patch_mm) & (
            (gy - row) * pitch <= self.spec.patch_mm
        )
        index = row * self.spec.columns + column
        inside &= (
            (column >= 0)
            & (column < self.spec.columns)
            & (row >= 0)
            & (index < len(self.spec.names))
        )
        inside &= local[:, 2] < 0.01
        weights = np.zeros((len(points), len(self.pigments)), dtype=np.float32)
        weights[np.flatnonzero(~inside), 0] = 1.0
        weights[np.flatnonzero(inside), 1 + index[inside]] = 1.0
        return MaterialSample(weights, np.zeros(len(points), dtype=np.uint8))


def sphere(T_room_centre: np.ndarray, spec: SphereSpec = SphereSpec()) -> SphereSet:
    return SphereSet("sphere", T_room_centre, np.zeros((1, 3)), spec.diameter_mm)


def ball_bar(T_room_bar: np.ndarray, spec: BallBarSpec = BallBarSpec()) -> SphereSet:
    """The two spheres of a ball bar (the bar itself, behind them, is not modelled)."""
    half = spec.distance_mm / 2
    return SphereSet(
        "ball-bar", T_room_bar, np.array([[-half, 0.0, 0.0], [half, 0.0, 0.0]]), spec.diameter_mm
    )


def flat_plane(T_room_plane: np.ndarray, spec: PlaneSpec = PlaneSpec()) -> Plate:
    return Plate(
        "plane",
        T_room_plane,
        (-spec.length_mm / 2, -spec.width_mm / 2),
        (spec.length_mm, spec.width_mm),
        20.0,
    )
