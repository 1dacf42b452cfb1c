"""Actuation-cost weights W_A (thesis eq. 5.8–5.9).

W_A enters the step as λ² q̇ᵀ W_A q̇ (eq. 5.8). The thesis: "if the mission
planner wants an exact minimum energy solution the weights will be the moving
mass or inertia of each link". For the unified system q = (s, q_a) the kinetic
energy is T = ½ q̇ᵀ M(q) q̇ with

    M(q) = [[(m_body + m_arm) I,  C(q_a)],
            [C(q_a)ᵀ,             M_a(q_a)]]                 (kg, kg·m, kg·m²)

(:class:`deltaquad.plan.arm.MassModel`). :class:`MovingMassWeights` uses its
diagonal (moving mass for the body coordinates, joint inertia for the arm,
eq. 5.9's diagonal form) or the full M(q).

Note (docs/planner.md): weighting by kinetic energy makes the *arm* the cheap
way to move the end-effector, since it moves a fraction of the mass the body
coordinates move; it cannot make the quadcopter do the motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .arm import ArmModel, MassModel


@runtime_checkable
class ActuationWeights(Protocol):
    """Gives W_A(q), (m, m), symmetric positive definite (eq. 5.9)."""

    def matrix(self, q: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class ConstantWeights:
    """Constant diagonal W_A = diag(``diagonal``), every entry > 0 (eq. 5.9)."""

    diagonal: np.ndarray

    def __post_init__(self) -> None:
        d = np.asarray(self.diagonal, float)
        if d.ndim != 1 or not np.all(d > 0) or not np.all(np.isfinite(d)):
            raise ValueError(f"actuation weights diagonal = {d} must be finite and > 0")
        object.__setattr__(self, "diagonal", d)

    def matrix(self, q: np.ndarray) -> np.ndarray:
        """W_A, independent of q."""
        if np.shape(q) != self.diagonal.shape:
            raise ValueError(f"q has shape {np.shape(q)}, weights are for {self.diagonal.shape}")
        return np.diag(self.diagonal)


def unified_mass_matrix(arm: ArmModel, body_mass: float, q: np.ndarray) -> np.ndarray:
    """Kinetic-energy matrix M(q) of body plus arm, T = ½ q̇ᵀ M q̇ (see module doc)."""
    if not isinstance(arm, MassModel):
        raise ValueError(f"{type(arm).__name__} has no mass_terms(); cannot build M(q)")
    if not body_mass > 0:
        raise ValueError(f"body_mass = {body_mass} must be > 0 kg")
    q = np.asarray(q, float)
    n = arm.dim
    m_arm, c, m_a = arm.mass_terms(q[n:])
    top = np.hstack([(body_mass + m_arm) * np.eye(n), c])
    bottom = np.hstack([c.T, m_a])
    return np.vstack([top, bottom])


@dataclass(frozen=True, eq=False)
class MovingMassWeights:
    """W_A from the real moving masses (eq. 5.9): diag(M(q)), or M(q) if ``full``.

    ``body_mass``: the quadcopter without the arm, kg. The arm's masses come
    from its ``mass_terms``. Both forms are positive definite when every link
    has mass (M_a[i, i] > 0).
    """

    arm: ArmModel
    body_mass: float
    full: bool = False

    def matrix(self, q: np.ndarray) -> np.ndarray:
        """W_A(q), kg on body coordinates, kg·m² on revolute joints."""
        mass = unified_mass_matrix(self.arm, self.body_mass, q)
        return mass if self.full else np.diag(np.diag(mass))
