"""One step of weighted, damped redundancy resolution (thesis eq. 5.3–5.13).

Unified coordinates q = (s, q_a) (m, rad), end-effector x = s + p(q_a),
J_u = [I  J(q_a)] (eq. 5.2). The step solves the regularised least-squares
problem

    min_q̇  ‖J_u q̇ − ẋ‖²_W + ‖J_T q̇ − q̇_T‖²_{W_T} + Σ_k w_k (a_kᵀ q̇ − b_k)²
           + λ² q̇ᵀ W_A q̇

whose normal equations are eq. 5.10 with W_LA = Σ w_k a_k a_kᵀ:

    q̇ = (J_uᵀ W J_u + W_LA + J_Tᵀ W_T J_T + λ² W_A)⁻¹
         (J_uᵀ W ẋ + J_Tᵀ W_T q̇_T + Σ_k w_k a_k b_k).

With λ > 0 and W_A ≻ 0 the matrix is positive definite at every
configuration, singular arms included (eq. 5.5).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from .constraints import SoftConstraint


def sat(alpha: np.ndarray, beta: np.ndarray | float) -> np.ndarray:
    """Element-wise saturation of the thesis (sec. 5.3): clip α to [−β, β], β ≥ 0."""
    b = np.asarray(beta, dtype=float)
    if np.any(b < 0) or not np.all(np.isfinite(b)):
        raise ValueError(f"saturation bound beta = {beta} must be finite and >= 0")
    return np.clip(np.asarray(alpha, dtype=float), -b, b)


def position_task_velocity(
    x_goal: np.ndarray, x: np.ndarray, k_x: float, delta: np.ndarray | float
) -> np.ndarray:
    """Saturated proportional end-effector velocity, eq. 5.4, m/s.

    ẋ = sat(k_x (x_d − x_e), δ), k_x in 1/s, δ the workspace speed bound in
    m/s (per axis). (The thesis calls δ "the maximum speed of each joint"; it
    bounds a workspace velocity, so it is the end-effector speed per axis.)
    """
    if not k_x > 0:
        raise ValueError(f"position gain k_x = {k_x} must be > 0 1/s")
    return sat(k_x * (np.asarray(x_goal, float) - np.asarray(x, float)), delta)


def configuration_task_velocity(
    q_goal: np.ndarray, q_a: np.ndarray, k_q: float, zeta: np.ndarray | float
) -> np.ndarray:
    """Saturated proportional joint velocity of the configuration task, eq. 5.13, rad/s.

    q̇_T = sat(k_q (q_a,d − q_a), ζ), k_q in 1/s, ζ the joint speed bound, rad/s.
    """
    if not k_q > 0:
        raise ValueError(f"configuration gain k_q = {k_q} must be > 0 1/s")
    return sat(k_q * (np.asarray(q_goal, float) - np.asarray(q_a, float)), zeta)


def unified_jacobian(arm_jacobian: np.ndarray) -> np.ndarray:
    """J_u = [I_n  J(q_a)], eq. 5.2; (n, n + n_joints)."""
    j = np.asarray(arm_jacobian, float)
    return np.hstack([np.eye(j.shape[0]), j])


def configuration_jacobian(n_body: int, n_joints: int) -> np.ndarray:
    """J_T = [0  I], eq. 5.12; (n_joints, n_body + n_joints)."""
    return np.hstack([np.zeros((n_joints, n_body)), np.eye(n_joints)])


def _check_psd(name: str, mat: np.ndarray, size: int, strict: bool) -> np.ndarray:
    m = np.asarray(mat, float)
    if m.shape != (size, size):
        raise ValueError(f"{name} has shape {m.shape}, expected ({size}, {size})")
    if not np.all(np.isfinite(m)) or not np.allclose(m, m.T, rtol=0, atol=1e-12 * (1 + abs(m).max())):
        raise ValueError(f"{name} must be finite and symmetric")
    low = np.linalg.eigvalsh(m).min()
    if (strict and not low > 0) or (not strict and low < -1e-12 * (1 + abs(m).max())):
        kind = "positive definite" if strict else "positive semi-definite"
        raise ValueError(f"{name} must be {kind}; smallest eigenvalue {low:.3g}")
    return m


def _overflow_is_an_error(fn):
    """Overflow of huge inputs ends in the function's own ValueError, not a numpy warning."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return fn(*args, **kwargs)

    return wrapper


@_overflow_is_an_error
def weighted_step(
    J_u: np.ndarray,
    xdot: np.ndarray,
    W: np.ndarray,
    W_A: np.ndarray,
    damping: float,
    J_T: np.ndarray | None = None,
    W_T: np.ndarray | None = None,
    qdot_T: np.ndarray | None = None,
    constraints: Sequence[SoftConstraint] = (),
    check: bool = True,
) -> np.ndarray:
    """Joint-rate step of eq. 5.10 (with eq. 5.7's W_LA built from ``constraints``).

    Arguments: J_u (n, m); ẋ (n,) m/s; W (n, n) ⪰ 0 task weight; W_A (m, m) ≻ 0
    actuation cost (eq. 5.9); λ = ``damping`` > 0 (eq. 5.5); optional
    configuration task J_T (r, m), W_T (r, r) ⪰ 0, q̇_T (r,) (eq. 5.11–5.13).
    Returns q̇ (m,) in the units of q per second, from a dense solve of the
    (positive-definite) normal matrix. ``check=False`` skips the (costly)
    symmetry/definiteness checks of the weights, for callers that validated
    them once.
    """
    J_u = np.asarray(J_u, float)
    if J_u.ndim != 2:
        raise ValueError(f"J_u has shape {J_u.shape}, expected (n, m)")
    n, m = J_u.shape
    xdot = np.asarray(xdot, float)
    if xdot.shape != (n,):
        raise ValueError(f"xdot has shape {xdot.shape}, expected ({n},)")
    if not (np.isfinite(J_u).all() and np.isfinite(xdot).all()):
        raise ValueError("J_u and xdot must be finite (a NaN or inf entry)")
    if not (damping > 0 and np.isfinite(damping)):
        raise ValueError(f"damping lambda = {damping} must be finite and > 0")
    if check:
        W = _check_psd("W", W, n, strict=False)
        W_A = _check_psd("W_A", W_A, m, strict=True)
    H = J_u.T @ W @ J_u + np.square(np.float64(damping)) * W_A
    g = J_u.T @ W @ xdot
    if J_T is not None:
        J_T = np.asarray(J_T, float)
        r = J_T.shape[0]
        if J_T.shape != (r, m) or W_T is None or qdot_T is None:
            raise ValueError(f"J_T {J_T.shape} needs shape (r, {m}) with W_T and qdot_T given")
        if check:
            W_T = _check_psd("W_T", W_T, r, strict=False)
        qdot_T = np.asarray(qdot_T, float)
        if qdot_T.shape != (r,):
            raise ValueError(f"qdot_T has shape {qdot_T.shape}, expected ({r},)")
        H = H + J_T.T @ W_T @ J_T
        g = g + J_T.T @ W_T @ qdot_T
    for c in constraints:
        if c.row.shape != (m,) or not c.weight >= 0:
            raise ValueError(f"constraint {c.name}: row {c.row.shape} must be ({m},), weight >= 0")
        H = H + c.weight * np.outer(c.row, c.row)
        g = g + c.weight * c.target * c.row
    qdot = np.linalg.solve(H, g) if np.isfinite(H).all() and np.isfinite(g).all() else None
    if qdot is None or not np.isfinite(qdot).all():
        raise ValueError("the step overflows (not finite): J_u, xdot or the weights are beyond any physical scale")
    return qdot


def resolve_step(
    J_u: np.ndarray,
    xdot: np.ndarray,
    W: np.ndarray,
    W_A: np.ndarray,
    damping: float,
    candidates: Sequence[SoftConstraint] = (),
    J_T: np.ndarray | None = None,
    W_T: np.ndarray | None = None,
    qdot_T: np.ndarray | None = None,
    check: bool = True,
) -> tuple[np.ndarray, list[SoftConstraint]]:
    """Eq. 5.10 with one-sided mechanical constraints (monotone active set).

    Start with no constraint active, solve, activate every candidate that the
    solution violates (a_kᵀ q̇ < b_k and w_k > 0), re-solve; repeat until no
    inactive candidate is violated. Constraints are only added, so this ends
    after at most len(candidates) + 1 solves and is deterministic.
    Returns (q̇, active constraints).
    """
    active: list[SoftConstraint] = []
    inactive = [c for c in candidates if c.weight > 0]
    while True:
        qdot = weighted_step(J_u, xdot, W, W_A, damping, J_T, W_T, qdot_T, active, check)
        violated = [c for c in inactive if float(c.row @ qdot) < c.target]
        if not violated:
            return qdot, active
        active.extend(violated)
        inactive = [c for c in inactive if c not in violated]


def limit_rates(qdot: np.ndarray, rate_max: np.ndarray) -> tuple[np.ndarray, float]:
    """Scale q̇ uniformly so that |q̇_i| ≤ rate_max_i; returns (q̇, scale ≤ 1).

    Uniform scaling keeps the direction of the optimal step (and so the
    end-effector direction); the thesis' `jsat`.
    """
    rate_max = np.asarray(rate_max, float)
    if rate_max.shape != np.shape(qdot) or not np.all(rate_max > 0):
        raise ValueError(f"rate_max = {rate_max} must be > 0 with the shape of qdot")
    ratio = float(np.max(np.abs(qdot) / rate_max))
    if ratio <= 1.0:
        return qdot, 1.0
    return qdot / ratio, 1.0 / ratio
