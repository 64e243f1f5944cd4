"""The data layer's texture stage: where the overlap's geometry leaves motions free (a plane:
the two slides along it and the turn about its normal), the texture feature settles them
(docs/decisions/0018).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from alignment import tolerances as tol
from alignment.cloud import Cloud, bounds
from alignment.constraint import Constraint, motion_about, twist_about
from alignment.texture import gaussian_blur


@dataclass(frozen=True)
class TextureFit:
    """The correction ``T_target_source`` (4, 4) after the texture stage, the feature's
    correlation over the source points that fall on the target's raster ``agreement`` (and
    ``agreement_start`` where the stage began), ``coverage`` the fraction of source points
    that did, and ``information`` (6, 6) what the texture says about the in-plane motions."""

    T_target_source: np.ndarray
    agreement: float
    agreement_start: float
    coverage: float
    information: np.ndarray


class _Raster:
    """A cloud's ``feature`` (n,) on a raster of pixels of ``pixel_mm`` in the plane through
    ``centre`` (3,) with axes ``u``, ``v`` (u x v = normal): the plane of its ``points`` (n, 3),
    or that of the raster ``like``. Each point is shared among its four nearest pixel centres,
    so that the raster is not biased by where in its pixel a point falls, then blurred by a
    normalised Gaussian of one pixel."""

    def __init__(
        self, points: np.ndarray, feature: np.ndarray, pixel_mm: float, like: _Raster | None = None
    ) -> None:
        if like is None:
            self.centre = points.mean(axis=0)
            _, _, axes = np.linalg.svd(
                points[:: max(1, len(points) // 20000)] - self.centre, full_matrices=False
            )
            self.u, self.v = axes[0], np.cross(np.cross(axes[0], axes[1]), axes[0])
        else:
            self.centre, self.u, self.v = like.centre, like.u, like.v
        self.pixel_mm = pixel_mm
        uv = self.project(points)
        self.low = bounds(uv).low - 3 * pixel_mm
        at = (uv - self.low) / pixel_mm - 0.5  # pixel k's centre at k
        corner = np.floor(at).astype(np.int64)
        shape = tuple(bounds(corner).high[::-1] + 4)
        total, count = np.zeros(shape[0] * shape[1]), np.zeros(shape[0] * shape[1])
        for dx, dy in (
            (0, 0),
            (1, 0),
            (0, 1),
            (1, 1),
        ):  # each point shared among its four nearest pixel centres
            share = np.abs(1 - dx - (at[:, 0] - corner[:, 0])) * np.abs(
                1 - dy - (at[:, 1] - corner[:, 1])
            )
            index = (corner[:, 1] + dy) * shape[1] + corner[:, 0] + dx
            total += np.bincount(index, share * feature, len(total))
            count += np.bincount(index, share, len(count))
        total, count = total.reshape(shape), count.reshape(shape)
        weight = gaussian_blur(count, 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.image = np.nan_to_num(gaussian_blur(total, 1.0) / weight)
        held = gaussian_blur((count > 0.05).astype(float), 1.0) > 0.5
        valid = ndimage.binary_erosion(
            held, iterations=2
        )  # the derivatives next to the edge would look across it
        gradient_v, gradient_u = (g / pixel_mm for g in np.gradient(self.image))
        # (4, rows x columns): the feature, its derivatives along u and v (per mm), and 1 where
        # the raster holds the cloud
        self.shape = self.image.shape
        self.planes = np.stack([self.image, gradient_u, gradient_v, valid.astype(float)]).reshape(
            4, -1
        )

    def project(self, points: np.ndarray) -> np.ndarray:
        """(n, 2) mm: ``points`` (n, 3) in the plane's axes."""
        offsets = points - self.centre
        return np.column_stack([offsets @ self.u, offsets @ self.v])

    def sample(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(inside (n,) bool, feature, d/du, d/dv) at ``uv`` (n, 2) mm, bilinear between pixel
        centres (plane by plane: numpy gathers one value a point far faster than rows of four)."""
        at = (uv - self.low) / self.pixel_mm - 0.5  # pixel k's centre at k
        corner = np.floor(at)
        wx, wy = at[:, 0] - corner[:, 0], at[:, 1] - corner[:, 1]
        column, row = corner[:, 0].astype(np.int64), corner[:, 1].astype(np.int64)
        rows, columns = self.shape
        inside = (column >= 0) & (row >= 0) & (column < columns - 1) & (row < rows - 1)
        start = np.where(inside, row * columns + column, 0)
        values = []
        for plane in self.planes:
            top, bottom = plane.take(start), plane.take(start + columns)
            top += (plane.take(start + 1) - top) * wx
            bottom += (plane.take(start + columns + 1) - bottom) * wx
            top += (bottom - top) * wy
            values.append(np.where(inside, top, 0.0))
        return values[3] > 0.5, values[0], values[1], values[2]


def _gain_offset(feature: np.ndarray, value: np.ndarray) -> tuple[float, float]:
    """(gain, offset) of the least-squares line ``value`` = gain ``feature`` + offset."""
    spread = float(np.var(feature)) if len(feature) > 10 else 0.0
    gain = (
        float(np.mean((feature - feature.mean()) * (value - value.mean())) / spread)
        if spread > 1e-12
        else 1.0
    )
    return gain, float(value.mean() - gain * feature.mean()) if len(feature) else 0.0


def _agreement(a: np.ndarray, b: np.ndarray) -> float:
    return (
        float(np.corrcoef(a, b)[0, 1]) if len(a) > 10 and a.std() > 1e-9 and b.std() > 1e-9 else 0.0
    )


def _misfit(
    uv: np.ndarray, feature: np.ndarray, sampled: tuple[np.ndarray, ...], pivot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(jacobian (m, 3), residual (m,)) of the points at ``uv`` (n, 2) mm that fall on the
    raster and misfit by at most :data:`tol.TEXTURE_OUTLIER_SIGMAS`: the raster's feature less
    the points' own (a gain and an offset between the two solved first), and its derivatives
    along (du, dv mm, dθ rad about ``pivot``); ``sampled``: the raster's
    :meth:`_Raster.sample` at ``uv``."""
    inside, value, du, dv = sampled
    gain, offset = _gain_offset(feature[inside], value[inside])
    residual = value - gain * feature - offset
    used = inside & (
        np.abs(residual)
        <= tol.TEXTURE_OUTLIER_SIGMAS
        * max(float(np.std(residual[inside])) if inside.any() else 0.0, 1e-12)
    )
    arm = uv[used] - pivot
    return np.column_stack(
        [du[used], dv[used], du[used] * -arm[:, 1] + dv[used] * arm[:, 0]]
    ), residual[used]


def _step(uv: np.ndarray, feature: np.ndarray, raster: _Raster, pivot: np.ndarray) -> np.ndarray:
    """One Gauss-Newton step (du, dv mm, dθ rad about ``pivot``) of the points at ``uv`` (n, 2)
    mm."""
    jacobian, residual = _misfit(uv, feature, raster.sample(uv), pivot)
    return (
        np.linalg.lstsq(jacobian, -residual, rcond=tol.TEXTURE_UNHELD)[0]
        if len(residual) > 10
        else np.zeros(3)
    )


def _precision(jacobian: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """(3, 3) what the misfit says about (du, dv, dθ): the Gauss-Newton normal matrix per
    point over the residual's variance (at least :data:`tol.TEXTURE_MIN_MISFIT` squared), times
    :data:`tol.TEXTURE_MISFIT_FRACTION` squared inverted: the overlap as a whole, not its
    points one by one (their errors share the two views' colour)."""
    if len(residual) <= 10:
        return np.zeros((3, 3))
    variance = max(float(np.var(residual)), tol.TEXTURE_MIN_MISFIT**2)
    return jacobian.T @ jacobian / (len(residual) * variance * tol.TEXTURE_MISFIT_FRACTION**2)


def _room_information(
    precision: np.ndarray, pivot_room: np.ndarray, u: np.ndarray, v: np.ndarray, normal: np.ndarray
) -> np.ndarray:
    """(6, 6) about the frame's origin (twist (rx, ry, rz, tx, ty, tz)): ``precision`` (3, 3)
    of the slides along ``u``, ``v`` (3,) of the point ``pivot_room`` (3,) mm and the turn
    about ``normal`` (u x v)."""
    to_plane = np.zeros((3, 6))
    to_plane[0] = np.concatenate([np.cross(pivot_room, u), u])
    to_plane[1] = np.concatenate([np.cross(pivot_room, v), v])
    to_plane[2, :3] = normal
    return to_plane.T @ precision @ to_plane


def _moved(uv: np.ndarray, pivot: np.ndarray, motion: np.ndarray) -> np.ndarray:
    """``uv`` (n, 2) turned by ``motion[2]`` rad about ``pivot`` (2,), then slid by
    ``motion[:2]`` mm."""
    c, s = np.cos(motion[2]), np.sin(motion[2])
    return (uv - pivot) @ np.array([[c, -s], [s, c]]).T + pivot + motion[:2]


def _settle(
    uv: np.ndarray,
    feature: np.ndarray,
    raster: _Raster,
    pivot: np.ndarray,
    motion: np.ndarray,
    step_mm: float,
) -> np.ndarray:
    """Gauss-Newton from ``motion`` until a step moves the points less than ``step_mm``."""
    extent = float(np.ptp(uv, axis=0).max())
    for _ in range(tol.TEXTURE_ITERATIONS):
        step = _step(_moved(uv, pivot, motion), feature, raster, pivot + motion[:2])
        motion = motion + step
        if np.hypot(*step[:2]) < step_mm and abs(step[2]) * extent < step_mm:
            break
    return motion


def _agreement_at(sampled: tuple[np.ndarray, ...], feature: np.ndarray) -> tuple[float, float]:
    """(the points' ``feature`` (n,) correlation with the raster's where it was ``sampled``
    (:meth:`_Raster.sample` at the points), the fraction of points on the raster)."""
    inside, value = sampled[:2]
    return _agreement(feature[inside], value[inside]), float(inside.mean())


def _raster_order(uv: np.ndarray, raster: _Raster, first: int) -> np.ndarray:
    """An order of the points at ``uv`` (n, 2) mm that keeps the first ``first`` of them first
    and runs along the raster's rows within each part, so that sampling reads it in order."""
    cell = np.floor((uv - raster.low) / raster.pixel_mm)
    key = cell[:, 1] * raster.shape[1] + cell[:, 0]
    return np.concatenate(
        [
            part[np.argsort(key[part], kind="stable")]
            for part in (np.arange(min(first, len(uv))), np.arange(first, len(uv)))
        ]
    )


def fit_texture(
    source: Cloud, target: Cloud, T: np.ndarray, constraint: Constraint, *, pixel_mm: float
) -> TextureFit:
    """The texture stage from the correction ``T`` (4, 4): ``source`` and ``target`` (same
    frame, both with a feature) registered along the plane, kept only along the motions the
    geometry (``constraint``, at ``T``, in the target's frame) leaves weak. The first steps
    take :data:`tol.TEXTURE_COARSE_POINTS` of the points, the last all
    :data:`tol.TEXTURE_POINTS`. Its information is what the final misfit says about the
    three motions in the plane (:func:`_precision`), wherever the geometry holds them or not.

    The target's feature is laid on a raster in the overlap's plane (:class:`_Raster`); the
    source's points, moved by the current correction, are projected into it, and Gauss-Newton
    finds the slides and the turn in the plane that best put each source point's feature on
    the target's there (a gain and an offset between the two measurements' features solved
    alongside), as direct image alignment does, points that misfit by more than
    :data:`tol.TEXTURE_OUTLIER_SIGMAS` left out of each step. Only the motions the geometry
    leaves free are taken; the rest stay the geometric stages'."""
    assert source.feature is not None and target.feature is not None  # the data layer's inputs
    raster = _Raster(target.points, target.feature, pixel_mm)
    sample = np.random.default_rng(0).choice(
        len(source.points), min(len(source.points), tol.TEXTURE_POINTS), replace=False
    )
    points = source.points[sample] @ T[:3, :3].T + T[:3, 3]
    uv, normal = raster.project(points), np.cross(raster.u, raster.v)
    own = _Raster(source.points @ T[:3, :3].T + T[:3, 3], source.feature, pixel_mm, like=raster)
    on_own, feature = own.sample(uv)[:2]  # the source's feature blurred as the target's is
    order = _raster_order(uv[on_own], raster, tol.TEXTURE_COARSE_POINTS)
    uv, feature = uv[on_own][order], feature[on_own][order]
    if len(uv) <= 10:
        return TextureFit(np.array(T, dtype=float), 0.0, 0.0, 0.0, np.zeros((6, 6)))
    pivot, coarse = (
        uv.mean(axis=0),
        slice(0, tol.TEXTURE_COARSE_POINTS),
    )  # the first of a random sample: a random subset
    motion = _settle(
        uv[coarse], feature[coarse], raster, pivot, np.zeros(3), tol.TEXTURE_COARSE_STEP_MM
    )
    motion = _settle(uv, feature, raster, pivot, motion, tol.TEXTURE_STEP_MM)
    pivot_room = raster.centre + pivot[0] * raster.u + pivot[1] * raster.v
    in_plane = motion_about(
        np.concatenate([motion[2] * normal, motion[0] * raster.u + motion[1] * raster.v]),
        pivot_room,
    )
    weak = constraint.directions[:, constraint.weak]
    along_weak = weak @ (weak.T @ twist_about(in_plane, constraint.centre, constraint.radius_mm))
    moved, pivot_moved = _moved(uv, pivot, motion), pivot + motion[:2]
    sampled = raster.sample(moved)  # once, for the agreement and the misfit
    agreement, coverage = _agreement_at(sampled, feature)
    information = _room_information(
        _precision(*_misfit(moved, feature, sampled, pivot_moved)),
        raster.centre + pivot_moved[0] * raster.u + pivot_moved[1] * raster.v,
        raster.u,
        raster.v,
        normal,
    )
    return TextureFit(
        motion_about(along_weak, constraint.centre, constraint.radius_mm) @ T,
        agreement,
        _agreement_at(raster.sample(uv), feature)[0],
        coverage,
        information,
    )
