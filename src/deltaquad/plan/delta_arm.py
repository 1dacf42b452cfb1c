"""The Delta manipulator as an :class:`~deltaquad.plan.arm.ArmModel`.

Wraps the core's kinematics (``deltaquad.delta.forward_kinematics``,
``jacobian``, ``passive_angles``, ``elbows``; thesis 3.2 and eq. 3.6);
nothing is re-implemented here. Frames (docs/conventions.md): the Delta base frame D is
parallel to the body frame B, its origin at ``mount_B`` in B; under the
planner's assumption 2 of Problem 5.1 (yaw aligned with W) and near-hover
attitude, B is parallel to W, so

    p(θ) = mount_B + p_D(θ)          [m],     J(θ) = ∂p_D/∂θ   [m/rad].

Limits planned for:

* actuated joints: ``joint_min``/``joint_max`` = [theta_min, theta_max], kept
  by the planner's joint-limit potential (eq. 5.7);
* passive joints (:class:`~deltaquad.plan.arm.LimitModel`): the swing β_i of
  each lower link (``delta.passive_angles``) must keep |β_i| ≤ passive_max;
  margin g_i = passive_max − |β_i| (rad), gradient by central differences of
  the core's FK + passive angles (h = 1e-6 rad; checked in
  ``tests/plan/test_delta_limits.py``).

With ``masses`` (a :class:`deltaquad.DeltaInertia`) it is also a
:class:`~deltaquad.plan.arm.MassModel`, for kinetic-energy actuation weights
(eq. 5.9), with the terms taken from the core's Newton–Euler dynamics (see
:meth:`DeltaArm.mass_terms`). Needs ``deltaquad._core``.
"""

from __future__ import annotations

import numpy as np

from .. import delta as _delta
from ..geometry import DeltaGeometry
from ..inertia import DeltaInertia
from .arm import LimitMargins, check_joints

_PASSIVE_NAMES = ("passive1", "passive2", "passive3")


class DeltaArm:
    """ArmModel for a Delta arm of geometry ``geometry`` mounted at ``mount_B`` (3,) m."""

    dim = 3
    n_joints = 3

    def __init__(self, geometry: DeltaGeometry, mount_B=(0.0, 0.0, 0.0), masses=None) -> None:
        mount = np.asarray(mount_B, dtype=float)
        if mount.shape != (3,) or not np.all(np.isfinite(mount)):
            raise ValueError(f"mount_B = {mount_B} must be a finite (3,) vector in m")
        if masses is not None and not isinstance(masses, DeltaInertia):
            raise ValueError(f"masses = {masses!r} must be a DeltaInertia")
        self.geometry = geometry
        self.mount_B = mount
        self.masses = masses
        self.joint_min = np.full(3, float(geometry.theta_min))
        self.joint_max = np.full(3, float(geometry.theta_max))

    def position(self, q_a: np.ndarray) -> np.ndarray:
        """Platform centre in B, m: mount_B + forward_kinematics(g, θ) (thesis 3.2.2).

        Joint limits are not checked here (the planner's potentials handle
        them); points outside the arms' reach raise UnreachableError.
        """
        theta = check_joints(self, q_a)
        p_D = _delta.forward_kinematics(self.geometry, theta, check_limits=False)
        return self.mount_B + p_D

    def jacobian(self, q_a: np.ndarray) -> np.ndarray:
        """J(θ) = ∂p/∂θ from the core (eq. 3.6), (3, 3) m/rad; SingularError at singular θ."""
        return _delta.jacobian(self.geometry, check_joints(self, q_a))

    def passive(self, q_a: np.ndarray) -> np.ndarray:
        """Passive-joint swings β (..., 3) rad at joint angles q_a (..., 3), through the core."""
        theta = np.asarray(q_a, float)
        p_D = _delta.forward_kinematics(self.geometry, theta, check_limits=False)
        return _delta.passive_angles(self.geometry, p_D)

    def limit_margins(self, q_a: np.ndarray, buffer: float) -> LimitMargins:
        """Passive-joint margins g_i = passive_max − |β_i| (rad) and ∂g/∂θ (3, 3).

        Gradient rows only for margins below ``buffer`` (NaN otherwise): central
        differences, one batched FK + passive-angle call of 6 points.
        """
        theta = check_joints(self, q_a)
        beta = self.passive(theta)
        margin = self.geometry.passive_max - np.abs(beta)
        grad = np.full((3, 3), np.nan)
        if np.any(margin < buffer):
            h = 1e-6
            pts = np.vstack([theta + h * np.eye(3), theta - h * np.eye(3)])
            b = self.passive(pts)
            dbeta = ((b[:3] - b[3:]) / (2 * h)).T      # dbeta[i, j] = ∂β_i/∂θ_j
            grad = -np.sign(beta)[:, None] * dbeta
        return LimitMargins(names=_PASSIVE_NAMES, margin=margin, gradient=grad)

    def mass_terms(self, q_a: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """(m_arm, C, M_a) of the :class:`MassModel` from the core's dynamics; needs ``masses``.

        With the body translating at ṡ, T_arm = ½ m_arm|ṡ|² + ṡᵀC θ̇ + ½ θ̇ᵀM_a θ̇
        (eq. 5.9's "moving mass or inertia"). At rest (θ̇ = 0, no gravity) the
        core's full Newton–Euler model (``delta.base_reaction``, thesis 3.3)
        gives, for a platform acceleration J e_j (θ̈ = e_j), the actuator torques
        τ = M_a e_j and the force on the airframe f_D = −C e_j (minus the rate of
        the arm's momentum m_arm ṡ + C θ̇). One batched call of three points.
        m_arm = 3 (upper arm + lower link) + platform + payload, kg; C in
        kg·m/rad, M_a in kg·m²/rad². Checked against sampled part masses in
        ``tests/plan/test_delta_mass.py``.
        """
        if self.masses is None:
            raise ValueError("DeltaArm has no masses; pass masses=DeltaInertia(...) for mass_terms")
        theta = check_joints(self, q_a)
        J = self.jacobian(theta)
        p_D = _delta.forward_kinematics(self.geometry, theta, check_limits=False)
        r = _delta.base_reaction(self.geometry, self.masses, np.repeat(p_D[None], 3, axis=0),
                                 np.zeros((3, 3)), J.T.copy(), gravity_D=(0.0, 0.0, 0.0),
                                 model="full", check_limits=False)
        M_a = r.tau.T
        return float(self.masses.moving_mass), -r.force_D.T, 0.5 * (M_a + M_a.T)

    def chain(self, q_a: np.ndarray) -> np.ndarray:
        """Mount and platform centre, (2, 3) m (for drawing; ``links`` draws the three arms)."""
        return np.vstack([self.mount_B, self.position(q_a)])

    def links(self, q_a: np.ndarray) -> np.ndarray:
        """Arm drawing points in B: per arm i the hinge, elbow and platform joint, m.

        q_a (3,) -> (3, 3, 3) [arm, point, xyz]; (N, 3) -> (N, 3, 3, 3).
        Hinge = centre of the elbow's circle, ½(elbow(θ_i) + elbow(θ_i + π)),
        from the core's elbows; platform joint = platform centre +
        platform_radius along the hinge's radial direction (docs/conventions.md).
        """
        theta = np.asarray(q_a, float)
        if theta.shape[-1:] != (3,) or theta.ndim > 2 or not np.all(np.isfinite(theta)):
            raise ValueError(f"q_a has shape {theta.shape} (or is not finite), expected (3,) or (N, 3)")
        elbow = _delta.elbows(self.geometry, theta)
        hinge = 0.5 * (elbow + _delta.elbows(self.geometry, theta + np.pi))
        p = _delta.forward_kinematics(self.geometry, theta, check_limits=False)
        radial = hinge / np.linalg.norm(hinge, axis=-1, keepdims=True)
        joint = p[..., None, :] + self.geometry.platform_radius * radial
        return self.mount_B + np.stack([hinge, elbow, joint], axis=-2)
