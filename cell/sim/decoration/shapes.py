"""Smooth building blocks of the procedural decoration: steps, smooth minimum, boxes, noise.

Functions take and return float64 arrays of one shape and never modify their inputs (except
:func:`fast_sin_turns`, which says so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_RELIEF_EDGE_MM = 0.75
"""Smallest width scale (``width``) of a relief edge (tanh steps): keeps the relief
band-limited, so that a 0.2 mm bicubic-spline raster reproduces it within about a micrometre
(tests/cell/sim/decoration/test_decoration.py checks it)."""


def smooth_step(x: np.ndarray, centre: float, width: float) -> np.ndarray:
    """0 -> 1 step ``0.5 (1 + tanh((x - centre) / width))``, shape of ``x``, float64.

    Computed as the logistic ``1 / (1 + exp(-2 (x - centre) / width))``: numpy's float64
    exp is vectorised, its tanh is not and is several times slower.
    """
    with np.errstate(over="ignore"):  # exp -> inf gives the correct limit 0
        return 1.0 / (1.0 + np.exp((x - centre) * (-2.0 / width)))


def smooth_band(x: np.ndarray, lo: float, hi: float, width: float) -> np.ndarray:
    """Smooth top-hat: about 1 for lo < x < hi, 0 outside, edges ``width`` wide."""
    return smooth_step(x, lo, width) * (1.0 - smooth_step(x, hi, width))


def quintic_ramp(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """C2 ramp: exactly 0 below ``lo``, 1 above ``hi``, quintic in between."""
    return _fade(np.clip((x - lo) / (hi - lo), 0.0, 1.0))


def quintic_ramp_derivative(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """d/dx of :func:`quintic_ramp`."""
    return _fade_d(np.clip((x - lo) / (hi - lo), 0.0, 1.0)) / (hi - lo)


def smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """C-infinity minimum ``-k log(exp(-a/k) + exp(-b/k))`` (at most ``k ln 2`` below min).

    The correction is computed only where ``|a - b| < 36 k`` (elsewhere it is < 1e-15 k).
    """
    m = np.minimum(a, b)
    gap = np.abs(a - b)
    idx = np.flatnonzero(gap < 36.0 * k)
    m[idx] -= k * np.log1p(np.exp(gap[idx] * (-1.0 / k)))
    return m


def inset_distance(u: np.ndarray, v: np.ndarray, box: Box, k: float = 1.0) -> np.ndarray:
    """Smooth distance inwards from the border of ``box`` (negative outside), mitred corners.

    The mitre crease along the diagonals is rounded by :func:`smooth_min` with scale ``k`` mm.
    """
    du = np.minimum(u - box.u0, box.u1 - u)
    dv = np.minimum(v - box.v0, box.v1 - v)
    return smooth_min(du, dv, k)


@dataclass(frozen=True)
class Box:
    """Axis-aligned rectangle ``[u0, u1] x [v0, v1]`` in section coordinates, mm."""

    u0: float
    u1: float
    v0: float
    v1: float

    def contains(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Boolean mask (n,) of points inside (closed) the box."""
        return (u >= self.u0) & (u <= self.u1) & (v >= self.v0) & (v <= self.v1)

    def expanded(self, margin: float) -> Box:
        """The box grown by ``margin`` mm on every side (shrunk if negative)."""
        m = margin
        return Box(self.u0 - m, self.u1 + m, self.v0 - m, self.v1 + m)

    @property
    def centre(self) -> tuple[float, float]:
        """(u, v) of the centre, mm."""
        return 0.5 * (self.u0 + self.u1), 0.5 * (self.v0 + self.v1)

    @property
    def size(self) -> tuple[float, float]:
        """(width, height), mm."""
        return self.u1 - self.u0, self.v1 - self.v0


class ValueNoise:
    """Seeded smooth 2-D value noise (quintic-faded lattice, C2), a sum of rotated octaves.

    ``value`` is roughly in [-1, 1] with zero mean; cell sizes in mm. The lattice covers
    ``box`` (grown by one cell); points outside it are clamped to its border values.
    """

    def __init__(
        self, box: Box, cells_mm: tuple[float, ...], amplitudes: tuple[float, ...], seed: int
    ) -> None:
        rng = np.random.default_rng(seed)
        self._octaves = [_Octave(box, c, a, rng) for c, a in zip(cells_mm, amplitudes, strict=True)]
        self._norm = 1.0 / np.sqrt(np.sum(np.square(amplitudes)) / 3.0)

    def value(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Noise at points, (n,) float64."""
        return self._norm * sum(o.value_grad(u, v, grad=False)[0] for o in self._octaves)

    def value_grad(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(value, d/du, d/dv), each (n,) float64."""
        parts = [o.value_grad(u, v, grad=True) for o in self._octaves]
        return tuple(self._norm * sum(p[i] for p in parts) for i in range(3))


class _Octave:
    """One rotated lattice of uniform [-1, 1] values with cell size ``cell`` mm."""

    def __init__(self, box: Box, cell: float, amp: float, rng: np.random.Generator) -> None:
        ang = rng.uniform(0.0, np.pi)
        self.cos, self.sin, self.cell = np.cos(ang), np.sin(ang), cell
        cu, cv = box.centre
        self.cu, self.cv = cu, cv
        half = 0.5 * np.hypot(*box.size) + 2.0 * cell
        self.n = int(np.ceil(2.0 * half / cell)) + 2
        self.origin = -half
        self.grid = amp * rng.uniform(-1.0, 1.0, (self.n + 1, self.n + 1))
        self.flat = self.grid.ravel()

    def value_grad(self, u: np.ndarray, v: np.ndarray, *, grad: bool) -> tuple[np.ndarray, ...]:
        """(value,) or (value, d/du, d/dv) at points, (n,) float64 each."""
        du, dv = u - self.cu, v - self.cv
        x = (du * self.cos + dv * self.sin - self.origin) * (1.0 / self.cell)
        y = (dv * self.cos - du * self.sin - self.origin) * (1.0 / self.cell)
        hi = self.n - 1e-9
        np.minimum(np.maximum(x, 0.0, out=x), hi, out=x)
        np.minimum(np.maximum(y, 0.0, out=y), hi, out=y)
        ix, iy = x.astype(np.intp), y.astype(np.intp)
        tx, ty = x - ix, y - iy
        i = iy * (self.n + 1) + ix
        g = self.flat
        a, b = np.take(g, i), np.take(g, i + 1)
        c, d = np.take(g, i + (self.n + 1)), np.take(g, i + (self.n + 2))
        fx, fy = _fade(tx), _fade(ty)
        top, bot = a + (b - a) * fx, c + (d - c) * fx
        val = top + (bot - top) * fy
        if not grad:
            return (val,)
        dx = _fade_d(tx) * ((b - a) + (d - c - b + a) * fy) / self.cell
        dy = _fade_d(ty) * (bot - top) / self.cell
        return val, dx * self.cos - dy * self.sin, dx * self.sin + dy * self.cos


def fast_sin_turns(turns: np.ndarray) -> np.ndarray:
    """sin(2 pi turns) (n,) float64 to about 1e-7 absolute; ``turns`` is overwritten (pass a
    temporary). The phase is reduced to [-0.5, 0.5] turns in float64, the sine taken in
    float32 (numpy's float64 sin is not vectorised here, and is several times slower)."""
    np.subtract(turns, np.rint(turns), out=turns)
    r32 = turns.astype(np.float32)
    r32 *= np.float32(2.0 * np.pi)
    return np.sin(r32, out=r32).astype(np.float64)


def fast_sin(x: np.ndarray) -> np.ndarray:
    """sin(x) (n,) float64 to about 1e-7 absolute (see :func:`fast_sin_turns`)."""
    return fast_sin_turns(x * (0.5 / np.pi))


def _fade(t: np.ndarray) -> np.ndarray:
    """Quintic fade 6t^5 - 15t^4 + 10t^3."""
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def _fade_d(t: np.ndarray) -> np.ndarray:
    """Derivative of :func:`_fade`: 30 t^2 (t - 1)^2."""
    s = t * (t - 1.0)
    return 30.0 * s * s
