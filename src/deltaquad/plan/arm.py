"""Kinematic arm models for the redundancy-resolution planner (thesis ch. 5).

The planner only needs, for the arm carried by the quadcopter, the position of
the end-effector in the body frame and its Jacobian (thesis eq. 5.2):

    p = p(q_a)               (dim,)      m
    ṗ = J(q_a) q̇_a           J: (dim, n)  m/rad

plus the joint limits. :class:`ArmModel` is that interface; every
implementation must pass ``tests/plan/test_arm_contract.py`` (J against
central finite differences of p, shapes, limits).

:class:`PlanarTwoLink` is the arm of thesis section 6.2 / Appendix D.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class ArmModel(Protocol):
    """What the planner needs from an arm (thesis eq. 5.2).

    Attributes
    ----------
    dim : int
        Workspace dimension n (2 for the planar case, 3 in space).
    n_joints : int
        Number of arm joints.
    joint_min, joint_max : ndarray (n_joints,)
        Joint limits, rad. ``joint_min < joint_max`` element-wise.

    Methods
    -------
    position(q_a) -> ndarray (dim,)
        End-effector position p(q_a) in the body frame, m.
    jacobian(q_a) -> ndarray (dim, n_joints)
        J(q_a) = ∂p/∂q_a, so that ṗ = J q̇_a; m/rad.
    chain(q_a) -> ndarray (k, dim)
        Points to draw the arm with, from the mount (body origin) to the
        end-effector, m. Only used for figures.
    """

    dim: int
    n_joints: int
    joint_min: np.ndarray
    joint_max: np.ndarray

    def position(self, q_a: np.ndarray) -> np.ndarray: ...

    def jacobian(self, q_a: np.ndarray) -> np.ndarray: ...

    def chain(self, q_a: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class MassModel(Protocol):
    """Optional: the arm's inertia, for kinetic-energy actuation weights (eq. 5.9).

    ``mass_terms(q_a)`` returns ``(m_arm, C, M_a)`` such that the kinetic
    energy of the arm, with the body translating at ṡ, is

        T_arm = ½ m_arm |ṡ|² + ṡᵀ C q̇_a + ½ q̇_aᵀ M_a q̇_a

    m_arm in kg, C (dim, n) in kg·m/rad, M_a (n, n) in kg·m²/rad².
    """

    def mass_terms(self, q_a: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True, eq=False)
class LimitMargins:
    """Margins of an arm's extra (non-box) limits at one configuration.

    ``names`` (K,) labels for reports; ``margin`` (K,) distance to each hard
    limit, > 0 inside, in rad for angular limits; ``gradient`` (K, n_joints)
    ∂margin/∂q_a, so that the margin's rate is gradient @ q̇_a. Only limits
    whose margin is below the caller's ``buffer`` need carry a gradient (the
    others may have NaN rows).
    """

    names: tuple[str, ...]
    margin: np.ndarray
    gradient: np.ndarray


@runtime_checkable
class LimitModel(Protocol):
    """Optional: limits that are not boxes on q_a, e.g. the Delta's passive joints.

    ``limit_margins(q_a, buffer)`` returns :class:`LimitMargins`; the planner
    turns every margin below ``buffer`` into a one-sided soft row with the
    smooth weight of eq. 5.7 (``constraints.margin_constraints``). Gradients
    are checked against finite differences in ``tests/plan/test_delta_limits.py``.
    """

    def limit_margins(self, q_a: np.ndarray, buffer: float) -> LimitMargins: ...


def check_joints(arm: ArmModel, q_a: np.ndarray) -> np.ndarray:
    """Return ``q_a`` as a float array of shape (n_joints,); ValueError otherwise."""
    q = np.asarray(q_a, dtype=float)
    if q.shape != (arm.n_joints,):
        raise ValueError(f"q_a has shape {q.shape}, expected ({arm.n_joints},)")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"q_a = {q} is not finite")
    return q


@dataclass(frozen=True, eq=False)
class PlanarTwoLink:
    """Planar two-link arm of thesis section 6.2 (Appendix D), in the x–y plane.

    Coordinates as in Appendix D: x horizontal, y vertical (up). Both joint
    coordinates are *absolute* link angles measured from +x towards +y:

        p(θ) = l1 (cos θ1, sin θ1) + l2 (cos θ2, sin θ2)                 [m]
        J(θ) = [[-l1 sin θ1, -l2 sin θ2],
                [ l1 cos θ1,  l2 cos θ2]]                                [m/rad]

    This is the parametrisation under which the thesis' "arm fully extended"
    goal (θ1, θ2) = (π/2, π/2) of Appendix D is a straight arm; physically it
    is an arm whose second link is driven from the base (belt/parallelogram),
    so that limits on the absolute angle are real joint limits.
    det J = l1 l2 sin(θ2 − θ1): singular when the arm is straight (θ1 = θ2).

    Fields: ``lengths`` (l1, l2) m; ``joint_min``/``joint_max`` rad;
    ``link_masses`` (m1, m2) kg of uniform rods; ``tip_mass`` kg at the
    end-effector (used only by :meth:`mass_terms`).
    """

    lengths: tuple[float, float] = (3.0, 2.0)
    joint_min: np.ndarray = None  # type: ignore[assignment]
    joint_max: np.ndarray = None  # type: ignore[assignment]
    link_masses: tuple[float, float] = (0.0, 0.0)
    tip_mass: float = 0.0
    dim: int = 2
    n_joints: int = 2

    def __post_init__(self) -> None:
        l1, l2 = (float(v) for v in self.lengths)
        if not (l1 > 0 and l2 > 0 and np.isfinite(l1) and np.isfinite(l2)):
            raise ValueError(f"lengths = {self.lengths} must be finite and > 0 m")
        lo = np.full(2, -np.inf) if self.joint_min is None else np.asarray(self.joint_min, float)
        hi = np.full(2, np.inf) if self.joint_max is None else np.asarray(self.joint_max, float)
        if lo.shape != (2,) or hi.shape != (2,) or not np.all(lo < hi):
            raise ValueError(f"joint limits min={lo}, max={hi} rad must be (2,) with min < max")
        masses = tuple(float(m) for m in self.link_masses)
        if len(masses) != 2 or min(masses) < 0 or self.tip_mass < 0:
            raise ValueError(
                f"link_masses = {self.link_masses}, tip_mass = {self.tip_mass} must be >= 0 kg"
            )
        object.__setattr__(self, "lengths", (l1, l2))
        object.__setattr__(self, "joint_min", lo)
        object.__setattr__(self, "joint_max", hi)
        object.__setattr__(self, "link_masses", masses)

    def position(self, q_a: np.ndarray) -> np.ndarray:
        """End-effector position p(θ) in the body frame, m (eq. 5.2's p)."""
        t1, t2 = check_joints(self, q_a)
        l1, l2 = self.lengths
        return np.array([l1 * np.cos(t1) + l2 * np.cos(t2), l1 * np.sin(t1) + l2 * np.sin(t2)])

    def jacobian(self, q_a: np.ndarray) -> np.ndarray:
        """J(θ) = ∂p/∂θ, (2, 2), m/rad (eq. 5.2's J)."""
        t1, t2 = check_joints(self, q_a)
        l1, l2 = self.lengths
        return np.array(
            [[-l1 * np.sin(t1), -l2 * np.sin(t2)], [l1 * np.cos(t1), l2 * np.cos(t2)]]
        )

    def chain(self, q_a: np.ndarray) -> np.ndarray:
        """Mount, elbow and end-effector, (3, 2), m."""
        t1, t2 = check_joints(self, q_a)
        l1, l2 = self.lengths
        elbow = l1 * np.array([np.cos(t1), np.sin(t1)])
        return np.vstack([np.zeros(2), elbow, elbow + l2 * np.array([np.cos(t2), np.sin(t2)])])

    def mass_terms(self, q_a: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Arm inertia terms (m_arm, C, M_a) of :class:`MassModel`.

        Uniform rod i (mass m_i, length l_i) has its centre at l_i/2 along the
        link and inertia m_i l_i²/12 about it; the tip mass m_e sits at p.
        With u_i = (cos θ_i, sin θ_i) and u_i' = du_i/dθ_i, the centre
        velocities are  ṡ + (l1/2) u1' θ̇1,  ṡ + l1 u1' θ̇1 + (l2/2) u2' θ̇2,
        and the tip ṡ + J θ̇. Each point mass m with velocity ṡ + G θ̇ adds
        m to m_arm, m G to C and m GᵀG to M_a; rods add m_i l_i²/12 to M_a[i, i].
        """
        t1, t2 = check_joints(self, q_a)
        l1, l2 = self.lengths
        m1, m2 = self.link_masses
        d1 = np.array([-np.sin(t1), np.cos(t1)])
        d2 = np.array([-np.sin(t2), np.cos(t2)])
        g1 = np.column_stack([0.5 * l1 * d1, np.zeros(2)])
        g2 = np.column_stack([l1 * d1, 0.5 * l2 * d2])
        ge = np.column_stack([l1 * d1, l2 * d2])
        m_arm = m1 + m2 + self.tip_mass
        c = m1 * g1 + m2 * g2 + self.tip_mass * ge
        m_a = m1 * g1.T @ g1 + m2 * g2.T @ g2 + self.tip_mass * ge.T @ ge
        m_a = m_a + np.diag([m1 * l1**2 / 12.0, m2 * l2**2 / 12.0])
        return m_arm, c, m_a
