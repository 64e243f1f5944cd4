"""The decoder's steps written plainly in numpy: the reference the compiled decoder is
checked against (tests) and timed against (bench/decode.py). Same inputs, same results."""

from __future__ import annotations

import numpy as np

from headdriver.camera_model import CameraModel
from headdriver.sequence_layout import SequenceLayout


def _gray_to_binary(code: np.ndarray) -> np.ndarray:
    value, shift = code.copy(), code >> 1
    while shift.any():
        value ^= shift
        shift >>= 1
    return value


def _bits(
    stack: np.ndarray, frames: np.ndarray, inverses: np.ndarray, threshold: np.ndarray
) -> np.ndarray:
    code = np.zeros(stack.shape[1:], dtype=np.int64)
    for frame, inverse in zip(frames, inverses, strict=True):
        reference = stack[inverse] if inverse >= 0 else threshold
        code = (code << 1) | (stack[frame] > reference)
    return code


def _period_index(
    stack: np.ndarray, layout: SequenceLayout, mean_dn: np.ndarray, phi: np.ndarray
) -> np.ndarray:
    threshold = (
        mean_dn
        if layout.white < 0
        else 0.5 * (stack[layout.white].astype(np.float64) + stack[layout.black])
    )
    code = _bits(stack, layout.gray, layout.gray_inverse, threshold)
    k1 = _gray_to_binary(code)
    if layout.complement < 0:
        return k1
    fine = _bits(
        stack, np.array([layout.complement]), np.array([layout.complement_inverse]), threshold
    )
    k2 = (_gray_to_binary((code << 1) | fine) + 1) >> 1
    q = np.pi / 4
    agree = np.where(
        (phi >= q) & (phi < 3 * q),
        k2 == k1,
        np.where((phi >= 5 * q) & (phi < 7 * q), k2 == k1 + 1, (k2 == k1) | (k2 == k1 + 1)),
    )
    k = np.where(phi < 2 * q, k2, np.where(phi >= 6 * q, k2 - 1, k1))
    return np.where(agree, k, -1)


def decode_hdr_reference(
    stack: np.ndarray,
    layout: SequenceLayout,
    *,
    projector_length: int,
    edge_margin: float,
    black_level: float,
    saturation_dn: int,
    shot_dn: float,
    read_dn: float,
    min_ratio: float,
) -> tuple[np.ndarray, ...]:
    """(position, modulation, mean, exposure) (h, w) from ``stack`` (E, F, h, w) uint16."""
    exposures = stack.shape[0]
    data = stack[:, layout.phase].astype(np.float64) - black_level
    s = np.tensordot(np.sin(layout.shifts), data, axes=([0], [1]))
    c = np.tensordot(np.cos(layout.shifts), data, axes=([0], [1]))
    mean = data.mean(axis=1)
    modulation = 2.0 / layout.steps * np.hypot(s, c)
    saturated = (stack[:, layout.phase] >= saturation_dn).any(axis=1)
    noise = np.sqrt(np.maximum(mean, 0) * shot_dn + read_dn**2)
    candidate = ~saturated & (modulation >= min_ratio * noise)
    phi = np.mod(np.arctan2(s, c), 2 * np.pi)
    positions = np.full(modulation.shape, np.nan)
    for e in range(exposures):
        used = list(layout.gray) + [layout.white, layout.complement]
        code_saturated = (stack[e, [i for i in used if i >= 0]] >= saturation_dn).any(axis=0)
        k = _period_index(stack[e], layout, mean[e] + black_level, phi[e])
        position = layout.period_px * (k + phi[e] / (2 * np.pi))
        inside = (position >= edge_margin) & (position <= projector_length - 1 - edge_margin)
        ok = candidate[e] & ~code_saturated & (k >= 0)
        positions[e] = np.where(ok & inside, position, np.where(ok, -np.inf, np.nan))
    order = np.argsort(-np.where(candidate, modulation, -1.0), axis=0)
    out = np.full(modulation.shape[1:], np.nan)
    chosen = np.full(modulation.shape[1:], -1)
    for rank in range(exposures - 1, -1, -1):
        e = order[rank]
        value = np.take_along_axis(positions, e[None], 0)[0]
        take = ~np.isnan(value)
        out[take], chosen[take] = value[take], e[take]
    out[np.isinf(out)] = np.nan
    chosen[np.isnan(out)] = -1
    pick = np.maximum(chosen, 0)[None]
    return (
        out.astype(np.float32),
        np.where(chosen >= 0, np.take_along_axis(modulation, pick, 0)[0], 0).astype(np.float32),
        np.where(chosen >= 0, np.take_along_axis(mean, pick, 0)[0], 0).astype(np.float32),
        chosen.astype(np.int8),
    )


def discontinuity_filter_reference(
    position: np.ndarray, threshold_px: float, max_differing: int
) -> np.ndarray:
    """The compiled filter's rule with shifted arrays."""
    padded = np.pad(position.astype(np.float64), 1, constant_values=np.nan)
    h, w = position.shape
    differing, complete = np.zeros((h, w), int), np.zeros((h, w), int)
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = padded[1 - dy : 1 - dy + h, 1 - dx : 1 - dx + w]
        b = padded[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
        both = np.isfinite(a) & np.isfinite(b)
        complete += both
        differing += both & (np.abs(position - 0.5 * (a + b)) > threshold_px)
    return np.isfinite(position) & (differing * 4 <= max_differing * complete)


def triangulate_reference(
    position: np.ndarray,
    valid: np.ndarray,
    camera: CameraModel,
    T_head_cam: np.ndarray,
    projector: CameraModel,
    iterations: int = 3,
) -> np.ndarray:
    """Points (h, w, 3) float32: Newton along each ray with numerical derivatives."""
    h, w = position.shape
    d = camera.pixel_grid_rays().astype(np.float64) @ T_head_cam[:3, :3].T
    o = T_head_cam[:3, 3]
    target = position.ravel().astype(np.float64)
    a = (target - projector.cx) / projector.fx
    s = (a * o[2] - o[0]) / (d[:, 0] - a * d[:, 2])

    def column(s_value: np.ndarray) -> np.ndarray:
        points = o + s_value[:, None] * d
        return projector.project(points)[:, 0]

    for _ in range(iterations):
        u = column(s)
        slope = (column(s + 1e-3) - u) / 1e-3
        s = s - (u - target) / slope
    points = (o + s[:, None] * d).reshape(h, w, 3)
    points[~(valid & np.isfinite(position))] = np.nan
    return points.astype(np.float32)
