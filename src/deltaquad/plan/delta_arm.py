"""The Delta manipulator as an :class:`~deltaquad.plan.arm.ArmModel`.

Wraps the core's kinematics (``deltaquad.delta.forward_kinematics`` and
``deltaquad.delta.jacobian``, thesis 3.2 and eq. 3.6); nothing is
re-implemented here. Frames (DESIGN.md): the Delta base frame D is parallel to
the body frame B, its origin at ``mount_B`` in B; under the planner's
assumption 2 of Problem 5.1 (yaw aligned with W) and near-hover attitude, B
is parallel to W, so

    p(θ) = mount_B + p_D(θ)          [m],     J(θ) = ∂p_D/∂θ   [m/rad].

Importing this module needs the compiled extension (``deltaquad._core``).
The planner's joint-limit potential keeps θ inside [theta_min, theta_max];
passive-joint limits are not planned for (the core reports them through
``deltaquad.delta.reachability``).
"""

from __future__ import annotations

import numpy as np

from .. import delta as _delta
from ..geometry import DeltaGeometry
from .arm import check_joints


class DeltaArm:
    """ArmModel for a Delta arm of geometry ``geometry`` mounted at ``mount_B`` (3,) m."""

    dim = 3
    n_joints = 3

    def __init__(self, geometry: DeltaGeometry, mount_B=(0.0, 0.0, 0.0)) -> None:
        mount = np.asarray(mount_B, dtype=float)
        if mount.shape != (3,) or not np.all(np.isfinite(mount)):
            raise ValueError(f"mount_B = {mount_B} must be a finite (3,) vector in m")
        self.geometry = geometry
        self.mount_B = mount
        self.joint_min = np.full(3, float(geometry.theta_min))
        self.joint_max = np.full(3, float(geometry.theta_max))

    def position(self, q_a: np.ndarray) -> np.ndarray:
        """Platform centre in B, m: mount_B + forward_kinematics(g, θ) (thesis 3.2.2).

        Joint limits are not checked here (the planner's potential handles
        them); points outside the arms' reach raise UnreachableError.
        """
        theta = check_joints(self, q_a)
        p_D = _delta.forward_kinematics(self.geometry, theta, check_limits=False)
        return self.mount_B + p_D

    def jacobian(self, q_a: np.ndarray) -> np.ndarray:
        """J(θ) = ∂p/∂θ from the core (eq. 3.6), (3, 3) m/rad; SingularError at singular θ."""
        return _delta.jacobian(self.geometry, check_joints(self, q_a))

    def chain(self, q_a: np.ndarray) -> np.ndarray:
        """Mount and platform centre, (2, 3) m (for drawing)."""
        return np.vstack([self.mount_B, self.position(q_a)])
