"""Mechanical constraints as one-sided soft rate constraints (thesis eq. 5.6–5.7).

Thesis eq. 5.7 adds a diagonal potential W_LA(q) = diag(L_i(q_i)) to the
normal matrix. Each diagonal entry L_i is the weight of a cost L_i·q̇_i², i.e.
of a soft row "q̇_i = 0". We write every mechanical constraint k the same way,
as a row a_k (m,), a target rate b_k and a weight w_k ≥ 0:

    cost_k = w_k (a_kᵀ q̇ − b_k)²,      so   W_LA = Σ w_k a_k a_kᵀ,
                                             r_LA = Σ w_k a_k b_k

(the thesis' diagonal is a_k = e_i, b_k = 0). A constraint only acts when the
motion would violate "a_kᵀ q̇ ≥ b_k" (see :func:`deltaquad.plan.step.resolve_step`),
so it brakes motion towards a limit and never motion away from it.

Weights follow the smooth buffer of eq. 5.7 (corrected, see docs/planner.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import LimitMargins
from .obstacle import Obstacle, distance_and_gradient


@dataclass(frozen=True, eq=False)
class SoftConstraint:
    """One soft rate constraint a·q̇ ≥ b with weight w (eq. 5.7, generalised).

    ``name``: which limit (for reports); ``row`` a (m,); ``target`` b (units of
    a·q̇: m/s or rad/s); ``weight`` w ≥ 0; ``margin``: distance to the hard
    limit, > 0 on the allowed side (m or rad).
    """

    name: str
    row: np.ndarray
    target: float
    weight: float
    margin: float


def buffer_weight(margin: float, width: float, w_max: float) -> float:
    """Smooth buffer weight of eq. 5.7 (corrected Appendix D form), dimensionless.

        w(δ) = w_max                              δ ≤ 0      (at or past the limit)
             = w_max (1 + cos(π δ / width)) / 2    0 < δ < width
             = 0                                   δ ≥ width

    δ = margin to the limit. C¹: w and w' are continuous at δ = 0 and δ = width.
    (Appendix D prints w_max/2·cos(π δ/width), which jumps from 0 to −w_max/2
    at the buffer edge and from w_max to w_max/2 at the limit.)
    """
    if not width > 0:
        raise ValueError(f"buffer width = {width} must be > 0")
    if not w_max >= 0:
        raise ValueError(f"buffer weight w_max = {w_max} must be >= 0")
    if margin <= 0.0:
        return float(w_max)
    if margin >= width:
        return 0.0
    return float(w_max * 0.5 * (1.0 + np.cos(np.pi * margin / width)))


def joint_limit_constraints(
    q_a: np.ndarray,
    joint_min: np.ndarray,
    joint_max: np.ndarray,
    n_body: int,
    buffer: float,
    weight: float,
    return_gain: float,
    rate_limit: float,
) -> list[SoftConstraint]:
    """Joint-limit rows for arm joints inside their buffer (eq. 5.7).

    For joint i with margin δ = q_i − q_min,i < buffer: row a = e_(n_body+i),
    b = 0 inside the limits, b = min(k_r·(−δ), ρ̇) past the limit (push back),
    w = buffer_weight(δ). Upper limits use a = −e and δ = q_max,i − q_i.
    Units: q in rad, ``return_gain`` 1/s, ``rate_limit`` rad/s.
    """
    q_a = np.asarray(q_a, float)
    m = n_body + q_a.shape[0]
    out: list[SoftConstraint] = []
    for i, qi in enumerate(q_a):
        for side, margin, sign in (
            ("min", qi - joint_min[i], 1.0),
            ("max", joint_max[i] - qi, -1.0),
        ):
            if margin >= buffer:
                continue
            row = np.zeros(m)
            row[n_body + i] = sign
            target = 0.0 if margin >= 0 else min(return_gain * (-margin), rate_limit)
            out.append(
                SoftConstraint(
                    name=f"joint_limit:q{i + 1}_{side}",
                    row=row,
                    target=target,
                    weight=buffer_weight(margin, buffer, weight),
                    margin=float(margin),
                )
            )
    return out


def margin_constraints(
    margins: LimitMargins,
    n_body: int,
    buffer: float,
    weight: float,
    return_gain: float,
    rate_limit: float,
) -> list[SoftConstraint]:
    """Rows for general limits g_k(q_a) ≥ 0 inside their buffer (eq. 5.7, generalised).

    The joint-limit rows above are the case g = q_i − q_min (gradient e_i).
    Here a limit k with margin δ_k = g_k(q_a) < buffer gives the row
    a = [0, ∇g_k] (so aᵀq̇ = ġ_k), b = 0 inside the limit, b = min(k_r(−δ), ρ̇)
    past it, and w = buffer_weight(δ_k, buffer, weight). Used for the Delta's
    passive-joint swing (g = passive_max − |β_i|). Units as the margins (rad).
    """
    if not buffer > 0:
        raise ValueError(f"limit buffer = {buffer} must be > 0")
    margin = np.asarray(margins.margin, float)
    grad = np.asarray(margins.gradient, float)
    if grad.ndim != 2 or grad.shape[0] != margin.shape[0] or len(margins.names) != margin.shape[0]:
        raise ValueError(f"margins {margin.shape}, gradient {grad.shape}, {len(margins.names)} names disagree")
    out: list[SoftConstraint] = []
    for name, d, g in zip(margins.names, margin, grad):
        if d >= buffer:
            continue
        if not np.all(np.isfinite(g)):
            raise ValueError(f"limit {name}: gradient {g} not finite inside the buffer")
        row = np.concatenate([np.zeros(n_body), g])
        target = 0.0 if d >= 0 else min(return_gain * (-d), rate_limit)
        out.append(SoftConstraint(name=f"limit:{name}", row=row, target=float(target),
                                  weight=buffer_weight(d, buffer, weight), margin=float(d)))
    return out


def obstacle_constraint(
    obstacle: Obstacle,
    point: np.ndarray,
    point_jacobian: np.ndarray,
    influence: float,
    weight: float,
    repel_gain: float,
    rate_limit: float,
) -> SoftConstraint | None:
    """Obstacle row for one vehicle point inside the region of influence (sec. 5.5 (ii)).

    With d = d(point) and ṗ = G q̇ (G = ``point_jacobian``, (dim, m); for the
    quadcopter body G = [I 0]) the rate of the distance is ḋ = ∇dᵀ G q̇.
    Inside the region of influence, d < ρ, we ask

        ∇dᵀ G q̇ ≥ b(d) = min(k_o (ρ − d), v_max)       [m/s]

    with weight w = buffer_weight(d, ρ, w_max): nothing at the edge of the
    region, w_max at the surface, so the body is pushed out and can not cross
    d = 0 while w_max dominates the other weights. Returns None for d ≥ ρ.
    (Replaces the negative weights of Appendix D, which can make the normal
    matrix singular; see docs/planner.md.)
    """
    if not influence > 0:
        raise ValueError(f"region of influence = {influence} must be > 0 m")
    dist, grads = distance_and_gradient(obstacle, point)
    d, grad = float(dist[0]), grads[0]
    if d >= influence:
        return None
    row = grad @ np.asarray(point_jacobian, float)
    target = min(repel_gain * (influence - d), rate_limit)
    return SoftConstraint(
        name=f"obstacle:{obstacle.name}",
        row=row,
        target=float(target),
        weight=buffer_weight(d, influence, weight),
        margin=d,
    )
