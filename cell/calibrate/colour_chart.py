"""Finding a colour chart's patches in a measurement of it, from geometry: its plane from the
scan's points, its place in that plane from the patch layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from cell.calibrate.artefacts import PatchChartSpec
from headdriver.calibration.artefact_fits import find_plane

RASTER_MM = 1.0
"""Cell size of the chart-plane raster the layout is matched in."""
SEARCH_MM = 30.0
"""How far from its nominal place, in the chart plane, the chart is looked for."""
PLANE_BAND_MM = 15.0
"""Points this close to the nominal chart plane are taken as the chart's."""
CORE_FRACTION = 0.5
"""Each patch is sampled over the central square of this fraction of its side."""
MIN_CORE_PIXELS = 20


class ColourChartError(ValueError):
    """The colour chart was not found, or not well enough, in a measurement of it."""


@dataclass(frozen=True)
class ChartPixels:
    """One camera's valid pixels on the chart: ``pixels`` (n, 2) int (x, y), ``points``
    (n, 3) head frame, ``chart_xy`` (n, 2) chart-plane coordinates, mm."""

    pixels: np.ndarray
    points: np.ndarray
    chart_xy: np.ndarray


@dataclass(frozen=True)
class LocatedChart:
    """``T_head_chart`` (4, 4) found; ``shift_mm`` (2,) of it in the chart plane from the
    nominal pose; ``normal`` (3,) the chart's unit normal towards the head; per camera and
    patch the rows of that camera's :class:`ChartPixels` in the patch's core."""

    T_head_chart: np.ndarray
    shift_mm: np.ndarray
    normal: np.ndarray
    cameras: tuple[ChartPixels, ...]
    patch_rows: tuple[tuple[np.ndarray, ...], ...]


def _to_chart(T_head_chart: np.ndarray, points: np.ndarray) -> np.ndarray:
    T = np.linalg.inv(T_head_chart)
    return points @ T[:3, :3].T + T[:3, 3]


def chart_pixels(
    points: np.ndarray, valid: np.ndarray, T_head_chart: np.ndarray, spec: PatchChartSpec
) -> ChartPixels:
    """The valid pixels of one camera's organised ``points`` (h, w, 3) whose points lie
    near the chart's plane and extent (with the search margin)."""
    y, x = np.nonzero(valid)
    head = points[y, x].astype(np.float64)
    local = _to_chart(T_head_chart, head)
    width, height = spec.size_mm
    near = (
        (np.abs(local[:, 2]) < PLANE_BAND_MM)
        & (local[:, 0] > -SEARCH_MM)
        & (local[:, 0] < width + SEARCH_MM)
    )
    near &= (local[:, 1] > -SEARCH_MM) & (local[:, 1] < height + SEARCH_MM)
    return ChartPixels(np.stack([x[near], y[near]], axis=1), head[near], local[near, :2])


def fitted_plane_frame(T_head_chart: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The chart frame turned so that its z axis is the normal of the plane found in
    ``points`` (n, 3) head frame (RANSAC, refitted on its inliers), its origin moved onto
    that plane."""
    plane = find_plane(points)
    normal = plane.normal if plane.normal @ T_head_chart[:3, 2] > 0 else -plane.normal
    x_axis = T_head_chart[:3, 0] - (T_head_chart[:3, 0] @ normal) * normal
    x_axis /= np.linalg.norm(x_axis)
    T = np.eye(4)
    T[:3, :3] = np.stack([x_axis, np.cross(normal, x_axis), normal], axis=1)
    origin = T_head_chart[:3, 3]
    T[:3, 3] = origin - ((origin - plane.point) @ normal) * normal
    return T


def layout_template(spec: PatchChartSpec) -> np.ndarray:
    """(rows, columns) float32 raster of the chart at RASTER_MM: each patch's mean
    reflectance over 500-600 nm (what a green channel sees), 0 on the surround. The
    patches' differences make the match unique even where the search exceeds their pitch."""
    width, height = spec.size_mm
    ys, xs = np.mgrid[0 : int(round(height / RASTER_MM)), 0 : int(round(width / RASTER_MM))]
    xs, ys = (xs + 0.5) * RASTER_MM, (ys + 0.5) * RASTER_MM
    template = np.zeros(xs.shape, np.float32)
    green = spec.spectra[:, 24:45].mean(axis=1)  # 500-600 nm on 380-780 nm at 5 nm
    for index in range(len(spec.names)):
        cx, cy = spec.patch_centre_mm(index)
        template[
            (np.abs(xs - cx) <= spec.patch_mm / 2) & (np.abs(ys - cy) <= spec.patch_mm / 2)
        ] = green[index]
    return template


def brightness_raster(
    chart_xy: np.ndarray, brightness: np.ndarray, spec: PatchChartSpec
) -> np.ndarray:
    """Mean ``brightness`` (n,) per RASTER_MM cell over the chart with the search margin
    around it (cells without a sample: the overall median)."""
    width, height = spec.size_mm
    columns, rows = (
        int(round((width + 2 * SEARCH_MM) / RASTER_MM)),
        int(round((height + 2 * SEARCH_MM) / RASTER_MM)),
    )
    cx = np.clip(((chart_xy[:, 0] + SEARCH_MM) / RASTER_MM).astype(int), 0, columns - 1)
    cy = np.clip(((chart_xy[:, 1] + SEARCH_MM) / RASTER_MM).astype(int), 0, rows - 1)
    total = np.bincount(cy * columns + cx, weights=brightness, minlength=rows * columns)
    count = np.bincount(cy * columns + cx, minlength=rows * columns)
    raster = np.full(rows * columns, np.median(brightness), dtype=np.float64)
    raster[count > 0] = total[count > 0] / count[count > 0]
    return raster.reshape(rows, columns).astype(np.float32)


def layout_shift(raster: np.ndarray, template: np.ndarray) -> np.ndarray:
    """(2,) mm: where in ``raster`` the layout matches best, relative to the nominal place."""
    scores = cv2.matchTemplate(raster, template, cv2.TM_CCOEFF_NORMED)
    row, column = np.unravel_index(np.argmax(scores), scores.shape)
    return np.array([column * RASTER_MM - SEARCH_MM, row * RASTER_MM - SEARCH_MM])


def _shifted(T_head_chart: np.ndarray, shift_mm: np.ndarray) -> np.ndarray:
    T = T_head_chart.copy()
    T[:3, 3] += T[:3, :2] @ shift_mm
    return T


def locate_chart(
    cameras_points: list[tuple[np.ndarray, np.ndarray]],
    brightness_of: list,
    T_head_chart: np.ndarray,
    spec: PatchChartSpec,
) -> LocatedChart:
    """The chart of ``spec`` near its nominal ``T_head_chart`` (4, 4).

    The operator mounts the chart where the cell asks for it, so its nominal pose is known to a
    few millimetres and about a degree. The measurement gives the rest: the chart's plane from
    the scan's points, and its place in that plane from the patch layout (bright patches on a
    black surround) matched against one colour image rasterised in chart coordinates. Each patch
    is then sampled over its core only (:data:`CORE_FRACTION`), so an error of a few millimetres
    left never reaches a patch edge.

    cameras_points: per camera its organised points (h, w, 3) head frame and valid mask
    (h, w); brightness_of: per camera a function of pixels (n, 2) -> (n,) brightness in one
    colour image (only relative values matter).
    """
    nominal = [chart_pixels(points, valid, T_head_chart, spec) for points, valid in cameras_points]
    if sum(len(c.pixels) for c in nominal) < MIN_CORE_PIXELS * len(spec.names):
        raise ColourChartError(
            "the colour chart was not found in the measurement (too few points where it should "
            "be): "
            "check that it is mounted at the place the cell asks for, facing the head"
        )
    plane = fitted_plane_frame(T_head_chart, np.concatenate([c.points for c in nominal]))
    on_plane = [ChartPixels(c.pixels, c.points, _to_chart(plane, c.points)[:, :2]) for c in nominal]
    brightness = np.concatenate([f(c.pixels) for f, c in zip(brightness_of, on_plane, strict=True)])
    raster = brightness_raster(np.concatenate([c.chart_xy for c in on_plane]), brightness, spec)
    shift = layout_shift(raster, layout_template(spec))
    found = _shifted(plane, shift)
    cameras = tuple(ChartPixels(c.pixels, c.points, c.chart_xy - shift) for c in on_plane)
    return LocatedChart(
        found, shift, -found[:3, 2], cameras, tuple(_patch_rows(c, spec) for c in cameras)
    )


def _patch_rows(pixels: ChartPixels, spec: PatchChartSpec) -> tuple[np.ndarray, ...]:
    half = CORE_FRACTION * spec.patch_mm / 2
    rows = []
    for index in range(len(spec.names)):
        cx, cy = spec.patch_centre_mm(index)
        rows.append(
            np.flatnonzero(
                (np.abs(pixels.chart_xy[:, 0] - cx) < half)
                & (np.abs(pixels.chart_xy[:, 1] - cy) < half)
            )
        )
    return tuple(rows)
