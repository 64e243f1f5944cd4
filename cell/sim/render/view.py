"""Everything one camera sees from one pose, reduced to per-pixel maps that make any frame:
``signal = exposure_ms * (projector * pattern radiance + sum(lit lights) + ambient)``.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from cell.design import LightPlacement
from cell.sim.head import VirtualHead
from cell.sim.render.kernels import project_points
from cell.sim.render.projection import PixelProjection, pixel_projection
from cell.sim.render.radiometry import SourceSpec, camera_sensitivities
from cell.sim.render.scene import Hits, SceneSnapshot
from cell.sim.render.shading import PlacedSource, ViewShader
from cell.sim.render.sources import unit
from cell.sim.room.surfaces import Surface, ViewRays
from headdriver.bayer import channel_of_pixels
from headdriver.camera_model import CameraModel

FOOTPRINT_GRID = 9


@dataclass(frozen=True)
class RigPose:
    """Where the head and the arm base really are, (4, 4) each, mm."""

    T_room_head: np.ndarray
    T_room_base: np.ndarray


@dataclass(frozen=True)
class Illumination:
    """The sources of the cell: spectra and strengths, and where the lights are mounted."""

    projector: SourceSpec
    lights: dict[str, SourceSpec]
    placements: tuple[LightPlacement, ...]
    ambient: SourceSpec


class LightMaps(Mapping[str, np.ndarray]):
    """Each light's map, shaded the first time it is asked for (a measurement without colour
    images never shades the six lights). Thread-safe."""

    _maps: dict[str, np.ndarray]

    def __init__(self, shade: Callable[[str], np.ndarray], names: Iterable[str]) -> None:
        self._shade, self._names, self._maps = shade, tuple(names), {}
        self._lock = threading.Lock()

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._names:
            raise KeyError(name)
        with self._lock:
            if name not in self._maps:
                self._maps[name] = self._shade(name)
            return self._maps[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


@dataclass(frozen=True)
class CameraView:
    """Per-pixel maps (h, w) float32, electrons per ms with the source fully on."""

    camera: CameraModel
    T_room_cam: np.ndarray
    hits: Hits
    projector_e_per_ms: np.ndarray
    projection: PixelProjection
    lights_e_per_ms: Mapping[str, np.ndarray]
    ambient_e_per_ms: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.camera.height, self.camera.width


def bayer_channels(camera: CameraModel, pattern: str) -> np.ndarray:
    """(h * w,) int8 channel (0 R, 1 G, 2 B) of every pixel, row-major."""
    return channel_of_pixels(pattern, (camera.height, camera.width)).ravel().astype(np.int8)


def view_rays(cameras: Sequence[CameraModel], T_room_cams: Sequence[np.ndarray]) -> ViewRays:
    """A sparse grid of rays (corners and edges included) of every camera, room frame."""
    origins, directions = [], []
    for camera, T in zip(cameras, T_room_cams, strict=True):
        u = np.linspace(0, camera.width - 1, FOOTPRINT_GRID)
        v = np.linspace(0, camera.height - 1, FOOTPRINT_GRID)
        pixels = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
        directions.append(camera.rays(pixels) @ T[:3, :3].T)
        origins.append(np.broadcast_to(T[:3, 3], directions[-1].shape))
    return ViewRays(np.concatenate(origins), np.concatenate(directions))


def place_sources(
    illumination: Illumination, pose: RigPose, head: VirtualHead
) -> dict[str, PlacedSource]:
    """Sources in the room for ``pose``: the projector is the head frame's origin and axis."""
    T_head, T_base = pose.T_room_head, pose.T_room_base
    placed = {
        "projector": PlacedSource(
            illumination.projector, T_head[:3, 3].copy(), T_head[:3, 2].copy()
        )
    }
    for p in illumination.placements:
        T = T_head if p.frame == "head" else T_base
        position = T[:3, :3] @ np.asarray(p.position_mm) + T[:3, 3]
        aim = T[:3, :3] @ np.asarray(p.aim_mm) + T[:3, 3]
        placed[p.name] = PlacedSource(illumination.lights[p.name], position, unit(aim - position))
    return placed


def render_views(
    surfaces: Sequence[Surface],
    head: VirtualHead,
    cameras: Sequence[CameraModel],
    pose: RigPose,
    illumination: Illumination,
    bayer: str,
) -> tuple[CameraView, ...]:
    """The views from ``pose`` of ``cameras`` (the head's, at the rendering scale)."""
    T_room_cams = [pose.T_room_head @ T for T in head.T_head_cams]
    detail_mm = 540.0 / cameras[0].fx
    snapshot = SceneSnapshot(surfaces, view_rays(cameras, T_room_cams), detail_mm=detail_mm)
    snapshot.cast(
        pose.T_room_head[:3, 3], np.array([[0.0, 0.0, 1.0]])
    )  # build the BVH once, before threads
    sources = place_sources(illumination, pose, head)
    jobs = [(cam, T) for cam, T in zip(cameras, T_room_cams, strict=True)]
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        views = pool.map(
            lambda job: _camera_view(
                snapshot, job[0], job[1], head, pose, sources, illumination, bayer
            ),
            jobs,
        )
        return tuple(views)


def _camera_view(
    snapshot: SceneSnapshot,
    camera: CameraModel,
    T_room_cam: np.ndarray,
    head: VirtualHead,
    pose: RigPose,
    sources: dict[str, PlacedSource],
    illumination: Illumination,
    bayer: str,
) -> CameraView:
    directions = camera.pixel_grid_rays().astype(np.float64) @ T_room_cam[:3, :3].T
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    hits = snapshot.cast(T_room_cam[:3, 3], directions)
    shader = ViewShader(
        snapshot,
        hits,
        bayer_channels(camera, bayer),
        T_room_cam[:3, 3],
        camera_sensitivities(),
        1.0 / camera.fx,
    )
    shape = (camera.height, camera.width)
    projector_e, lit = shader.source(sources["projector"])
    projection = _projector_coordinates(hits, lit, head, pose, shape, camera.fx)
    lights = LightMaps(
        lambda name: shader.source(sources[name])[0].reshape(shape), illumination.lights
    )
    ambient = shader.ambient(illumination.ambient).reshape(shape)
    return CameraView(
        camera, T_room_cam, hits, projector_e.reshape(shape), projection, lights, ambient
    )


def _projector_coordinates(
    hits: Hits,
    lit: np.ndarray,
    head: VirtualHead,
    pose: RigPose,
    shape: tuple[int, int],
    camera_fx: float,
) -> PixelProjection:
    T_head_room = np.linalg.inv(pose.T_room_head)
    projector = head.projector
    pixels, depth = np.empty((len(lit), 2)), np.empty(len(lit))
    project_points(
        hits.points,
        np.ascontiguousarray(T_head_room[:3, :3]),
        T_head_room[:3, 3].copy(),
        projector.fx,
        projector.fy,
        projector.cx,
        projector.cy,
        *projector.distortion,
        pixels,
        depth,
    )
    width, height = projector.width, projector.height
    inside = lit & (depth > 0) & (pixels[:, 0] >= -0.5) & (pixels[:, 0] <= width - 0.5)
    inside &= (pixels[:, 1] >= -0.5) & (pixels[:, 1] <= height - 0.5)
    sigma = head.projector_optics.blur_sigma_px(
        np.where(inside, depth, head.projector_optics.focus_mm)
    )
    return pixel_projection(
        pixels[:, 0].reshape(shape).astype(np.float32),
        pixels[:, 1].reshape(shape).astype(np.float32),
        sigma.reshape(shape).astype(np.float32),
        inside.reshape(shape),
        projector.fx / camera_fx,
    )
