"""Kinetic-energy terms of the Delta arm for the actuation weights W_A (thesis eq. 5.9).

With the body translating at ṡ (not rotating: thesis Problem 5.1, assumption 2)
and the arm moving at θ̇, the arm's kinetic energy is

    T_arm = ½ m_arm |ṡ|² + ṡᵀ C(θ) θ̇ + ½ θ̇ᵀ M_a(θ) θ̇

(:class:`deltaquad.plan.arm.MassModel`). Every velocity comes from the core's
kinematics: the platform velocity J θ̇ (``delta.jacobian``, eq. 3.6) and the
elbow velocity E_i θ̇_i, E_i = ∂elbow_i/∂θ_i by a central difference of the
core's ``delta.elbows`` (the elbow runs on a circle, so the difference is
exact to L h²/6 ≈ 2e-13 m/rad for h = 1e-5 rad). Parts:

* upper arm i (mass m1, centre at l1c from the hinge, inertia I1 about the
  hinge): centre velocity ṡ + (l1c/L) E_i θ̇_i; T = ½ m1|ṡ|² + m1 (l1c/L) ṡ·E_i θ̇_i + ½ I1 θ̇_i².
* lower link i (one parallelogram, mass m2, inertia I2 about its centre normal
  to it, length l): ends at the elbow (v_a = ṡ + E_i θ̇_i) and at the platform
  (v_b = ṡ + J θ̇); a rigid rod not spinning about its own axis has
  T = ½ m2 |(v_a + v_b)/2|² + ½ (I2/l²) |v_b − v_a|²  (I2 = m2 l²/12: the uniform rod).
* platform and payload (m_p + m_e, translating): T = ½ (m_p + m_e)|ṡ + J θ̇|².

:class:`DeltaMasses` carries the numbers under the field names of the dynamics
branch's ``deltaquad.DeltaInertia`` (not on main yet); any object with those
attributes can be passed instead (``DeltaInertia`` once it lands).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import delta as _delta
from ..geometry import DeltaGeometry

_FIELDS = ("upper_arm_mass", "upper_arm_com", "upper_arm_inertia", "lower_link_mass",
           "lower_link_inertia", "platform_mass", "payload_mass")


@dataclass(frozen=True)
class DeltaMasses:
    """Mass properties of the Delta's moving parts, SI (names as ``DeltaInertia``).

    Defaults are the dynamics branch's ``DeltaInertia`` defaults (all assumed
    there: 15 g upper arms with centre at 53 mm and 6.8e-5 kg·m² about the
    hinge, 10 g parallelograms with m l²/12, 30 g platform + gripper) and the
    thesis' 25 g payload (thesis 6.1.2).
    """

    upper_arm_mass: float = 0.015       # kg
    upper_arm_com: float = 0.053        # m from the actuated axis
    upper_arm_inertia: float = 6.8e-5   # kg m^2 about the actuated axis
    lower_link_mass: float = 0.010      # kg, one whole parallelogram
    lower_link_inertia: float = 3.3333e-5  # kg m^2 about its centre, normal to it
    platform_mass: float = 0.030        # kg
    payload_mass: float = 0.025         # kg

    def __post_init__(self) -> None:
        check_masses(self)

    @property
    def moving_mass(self) -> float:
        """3 upper arms + 3 lower links + platform + payload, kg."""
        return 3 * (self.upper_arm_mass + self.lower_link_mass) + self.platform_mass + self.payload_mass


def check_masses(masses) -> None:
    """ValueError naming the field unless every mass property is finite and ≥ 0
    (masses of upper arm, lower link and platform > 0)."""
    for name in _FIELDS:
        v = getattr(masses, name, None)
        if v is None or not np.isfinite(v) or v < 0:
            raise ValueError(f"{name} = {v!r} must be a finite number >= 0")
    for name in ("upper_arm_mass", "lower_link_mass", "platform_mass"):
        if not getattr(masses, name) > 0:
            raise ValueError(f"{name} = {getattr(masses, name)!r} must be > 0 kg")
    floor = masses.upper_arm_mass * masses.upper_arm_com**2
    if masses.upper_arm_inertia < floor:
        raise ValueError(f"upper_arm_inertia = {masses.upper_arm_inertia!r} must be >= "
                         f"upper_arm_mass * upper_arm_com^2 = {floor:.6g} kg m^2")


def moving_mass(masses) -> float:
    """Total moving mass of the arm, kg (3 (m1 + m2) + m_p + m_e)."""
    return 3 * (masses.upper_arm_mass + masses.lower_link_mass) + masses.platform_mass + masses.payload_mass


def elbow_rates(g: DeltaGeometry, theta: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """E (3, 3): row i = ∂elbow_i/∂θ_i in D, m/rad, central difference of the core's elbows."""
    theta = np.asarray(theta, float)
    e = _delta.elbows(g, np.vstack([theta + h, theta - h]))
    return (e[0] - e[1]) / (2.0 * h)


def delta_mass_terms(g: DeltaGeometry, masses, theta: np.ndarray, J: np.ndarray):
    """(m_arm, C (3, 3), M_a (3, 3)) of the module doc at θ, with J = jacobian(g, θ).

    Units: kg, kg·m/rad, kg·m²/rad².
    """
    E = elbow_rates(g, theta)
    m1, m2 = masses.upper_arm_mass, masses.lower_link_mass
    mp = masses.platform_mass + masses.payload_mass
    rot = masses.lower_link_inertia / g.lower_arm**2
    ratio = masses.upper_arm_com / g.upper_arm
    m_arm = 3 * (m1 + m2) + mp
    C = mp * J.copy()
    M_a = mp * J.T @ J + np.diag(np.full(3, masses.upper_arm_inertia))
    for i in range(3):
        Ga = np.zeros((3, 3))
        Ga[:, i] = E[i]                     # elbow velocity = Ga θ̇
        C[:, i] += m1 * ratio * E[i]
        mid = 0.5 * (Ga + J)                # link-centre velocity = ṡ + mid θ̇
        rel = J - Ga                        # v_b − v_a
        C += m2 * mid
        M_a += m2 * mid.T @ mid + rot * rel.T @ rel
    return float(m_arm), C, 0.5 * (M_a + M_a.T)
