"""Obstacles as signed-distance functions (thesis section 5.5, constraint (ii)).

The planner keeps a point of the vehicle (the quadcopter body, as in the
thesis) out of an obstacle through the signed distance d(p) and its gradient
∇d(p):  d > 0 in free space, d = 0 on the surface, d < 0 inside. Any object
with the two methods of :class:`Obstacle` can be used; two are provided:

* :class:`SineCurve`: the sine-wave obstacle of thesis fig. 6.13–6.15,
  y = A sin(x / L) + c, solid on one side of the curve (2-D).
* :class:`Box`: an axis-aligned box (any dimension), e.g. a shelf in 3-D.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Obstacle(Protocol):
    """A region of space to keep a point out of.

    ``signed_distance(p)``: p (dim,) or (N, dim) in m -> (N,) m, > 0 outside.
    ``gradient(p)``: -> (N, dim), ∂d/∂p (a unit vector wherever d is smooth).
    """

    dim: int
    name: str

    def signed_distance(self, points: np.ndarray) -> np.ndarray: ...

    def gradient(self, points: np.ndarray) -> np.ndarray: ...


def distance_and_gradient(obstacle: Obstacle, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d, ∇d) of ``obstacle`` at ``points``; one search if the obstacle offers
    ``distance_and_gradient`` itself, else its two protocol methods."""
    both = getattr(obstacle, "distance_and_gradient", None)
    if both is not None:
        return both(points)
    return obstacle.signed_distance(points), obstacle.gradient(points)


def as_points(points: np.ndarray, dim: int) -> np.ndarray:
    """Points as a finite (N, dim) float array; ValueError naming the shape otherwise."""
    p = np.asarray(points, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != dim:
        raise ValueError(f"points have shape {np.shape(points)}, expected ({dim},) or (N, {dim})")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain non-finite values")
    return p


@dataclass(frozen=True)
class SineCurve:
    """Curve y = amplitude·sin(x / length_scale) + offset; solid on one side.

    ``free_side`` = "below" means the free space is y < f(x) (a ceiling);
    "above" means y > f(x) (a floor). Units m.

    The signed distance is the exact Euclidean distance to the curve,

        d(p) = ± min_u ‖(u, f(u)) − p‖,

    found by sampling u on [x − D, x + D], D = |f(x) − y| (the vertical foot is
    a candidate, so the nearest point lies in that window), then refining the
    best sample with safeguarded Newton steps on φ'(u) = (u − x) + (f(u) − y) f'(u).
    At the foot point u*, ∇d = ± (f'(u*), −1)/√(1 + f'(u*)²): the curve normal.
    d is smooth on the free side closer than the smallest radius of curvature,
    L²/A (1.8 m for the thesis curve), beyond which the medial axis starts.
    """

    amplitude: float = 5.0
    length_scale: float = 3.0
    offset: float = 6.0
    free_side: str = "below"
    name: str = "sine_curve"
    dim: int = 2
    samples: int = 401

    def __post_init__(self) -> None:
        if self.free_side not in ("below", "above"):
            raise ValueError(f"free_side = {self.free_side!r}, expected 'below' or 'above'")
        if not (self.length_scale > 0 and np.isfinite(self.amplitude) and np.isfinite(self.offset)):
            raise ValueError(
                f"length_scale = {self.length_scale} must be > 0 m, amplitude/offset finite"
            )
        if self.samples < 3:
            raise ValueError(f"samples = {self.samples} must be >= 3")

    @property
    def _sign(self) -> float:
        return 1.0 if self.free_side == "below" else -1.0

    def height(self, x: np.ndarray) -> np.ndarray:
        """f(x) = A sin(x/L) + c, m."""
        return self.amplitude * np.sin(np.asarray(x, float) / self.length_scale) + self.offset

    def slope(self, x: np.ndarray) -> np.ndarray:
        """f'(x) = (A/L) cos(x/L)."""
        return self.amplitude / self.length_scale * np.cos(np.asarray(x, float) / self.length_scale)

    def _curvature_term(self, x: np.ndarray) -> np.ndarray:
        """f''(x) = −(A/L²) sin(x/L)."""
        return -self.amplitude / self.length_scale**2 * np.sin(x / self.length_scale)

    def foot(self, points: np.ndarray) -> np.ndarray:
        """Abscissa u* of the nearest curve point to each point, (N,) m.

        Samples the window [x − D, x + D] at spacing ≤ L/20 (at least 9 and at
        most ``samples`` points), then Newton steps kept inside the best
        sample's bracket until the step is below 1e-13 m.
        """
        p = as_points(points, 2)
        x, y = p[:, 0], p[:, 1]
        reach = np.abs(self.height(x) - y) + 1e-12
        count = int(np.clip(np.ceil(2.0 * reach.max() / (self.length_scale / 20.0)) + 1, 9, self.samples))
        t = np.linspace(-1.0, 1.0, count)
        u = x[:, None] + reach[:, None] * t[None, :]
        phi = (u - x[:, None]) ** 2 + (self.height(u) - y[:, None]) ** 2
        best = np.argmin(phi, axis=1)
        u0 = u[np.arange(len(x)), best]
        spacing = 2.0 * reach / (count - 1)
        lo, hi = u0 - spacing, u0 + spacing
        uk = u0
        for _ in range(30):
            f, fp, fpp = self.height(uk), self.slope(uk), self._curvature_term(uk)
            grad = (uk - x) + (f - y) * fp
            hess = 1.0 + fp**2 + (f - y) * fpp
            hess = np.where(hess > 1e-9, hess, 1.0 + fp**2)
            step = grad / hess
            uk = np.clip(uk - step, lo, hi)
            if np.max(np.abs(step)) < 1e-13:
                break
        return uk

    def distance_and_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(signed_distance, gradient) from one nearest-point search."""
        p = as_points(points, 2)
        u = self.foot(p)
        return self._distance(p, u), self._gradient(u)

    def _distance(self, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        dist = np.hypot(u - p[:, 0], self.height(u) - p[:, 1])
        side = np.sign(self.height(p[:, 0]) - p[:, 1]) * self._sign
        return np.where(side >= 0, dist, -dist)

    def _gradient(self, u: np.ndarray) -> np.ndarray:
        fp = self.slope(u)
        n = np.column_stack([fp, -np.ones_like(fp)]) / np.sqrt(1.0 + fp**2)[:, None]
        return self._sign * n

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed Euclidean distance to the curve, (N,) m, > 0 on the free side."""
        p = as_points(points, 2)
        return self._distance(p, self.foot(p))

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """∇d = ±(f'(u*), −1)/√(1 + f'(u*)²), (N, 2)."""
        return self._gradient(self.foot(points))


@dataclass(frozen=True, eq=False)
class Box:
    """Axis-aligned box centre ``center`` (dim,) m, half extents ``half`` (dim,) m.

    Exact signed distance with q = |p − c| − h:
        outside: d = ‖max(q, 0)‖,   inside: d = max_k q_k  (< 0).
    Gradient: outside sign(p − c)·max(q, 0)/d; inside sign(p_k − c_k) e_k for
    the face k = argmax q_k.
    """

    center: np.ndarray
    half: np.ndarray
    name: str = "box"

    def __post_init__(self) -> None:
        c = np.asarray(self.center, float)
        h = np.asarray(self.half, float)
        if c.ndim != 1 or c.shape != h.shape or not np.all(np.isfinite(c)):
            raise ValueError(f"center {c.shape} and half {h.shape} must be equal-length vectors")
        if not np.all(h > 0):
            raise ValueError(f"half extents = {h} must be > 0 m")
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "half", h)

    @property
    def dim(self) -> int:
        """Space dimension."""
        return int(self.center.shape[0])

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Exact signed distance to the box surface, (N,) m."""
        p = as_points(points, self.dim)
        q = np.abs(p - self.center) - self.half
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        return outside + inside

    def gradient(self, points: np.ndarray) -> np.ndarray:
        """∂d/∂p, (N, dim); unit length."""
        p = as_points(points, self.dim)
        rel = p - self.center
        sgn = np.where(rel >= 0, 1.0, -1.0)
        q = np.abs(rel) - self.half
        qp = np.maximum(q, 0.0)
        nrm = np.linalg.norm(qp, axis=1)
        g = np.zeros_like(p)
        out = nrm > 0
        g[out] = sgn[out] * qp[out] / nrm[out, None]
        k = np.argmax(q, axis=1)
        ins = np.flatnonzero(~out)
        g[ins, k[ins]] = sgn[ins, k[ins]]
        return g
