"""Parameters of the MuJoCo plant that are not the arm's (the arm's are
:class:`~deltaquad.DeltaGeometry`, :class:`~deltaquad.DeltaInertia`,
:class:`~deltaquad.SerialArm`): airframe, servo position loop, and physics options.
A unit and a source on every field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..params import check_finite, check_finite_positive, fail, param

_G = 9.81


@dataclass(frozen=True)
class Airframe:
    """Rigid airframe: everything but the moving arm and the arm's actuator housings.

    Body frame B: x forward, y left, z up, origin at the airframe's centre of mass
    (DESIGN.md). Rotors in X configuration, rotor k at azimuth 45 + 90 k deg.
    """

    mass: float = param(0.77, "kg", "assumed: 1.1 kg take-off (DESIGN.md) minus Delta (0.33 kg with servos)")
    inertia: tuple = param((6.0e-3, 6.0e-3, 1.1e-2), "kg m^2", "assumed: 7-inch frame, principal about the CoM, B axes")
    rotor_radius: float = param(0.15, "m", "assumed: 7-inch frame, ~300 mm motor-to-motor diagonal")
    rotor_height: float = param(0.02, "m", "assumed: rotor plane above the CoM")
    max_thrust: float = param(2.4 * _G / 4, "N", "thesis 2.1: ~2.4 kg-force total, per rotor")
    yaw_moment_ratio: float = param(0.016, "m", "assumed: rotor drag torque / thrust of 7-inch two-blade propellers")
    mount_offset: tuple = param((0.0, 0.0, -0.04), "m", "assumed: D origin below the CoM (frame B)")
    collision_half_size: tuple = param((0.12, 0.12, 0.03), "m", "assumed: landing-gear box for floor contact")

    def __post_init__(self) -> None:
        for name in ("mass", "rotor_radius", "max_thrust"):
            check_finite_positive(self, name)
        for name in ("rotor_height", "yaw_moment_ratio"):
            check_finite(self, name)
        for name in ("inertia", "mount_offset", "collision_half_size"):
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != 3 or not all(math.isfinite(x) for x in v):
                raise fail(self, name, getattr(self, name), "3 finite numbers")
            object.__setattr__(self, name, v)
        a, b, c = self.inertia
        if min(self.inertia) <= 0 or a + b < c or b + c < a or a + c < b:
            raise fail(self, "inertia", self.inertia, "positive principal moments obeying the triangle inequality")


@dataclass(frozen=True)
class ServoLoop:
    """Position loop of an RX-24F-like servo, as a MuJoCo actuator.

    torque = kp (theta_target - theta) + kv (theta_dot_target - theta_dot), clipped to
    +-stall_torque. MuJoCo's affine actuator damps towards zero velocity, so the
    builder's targets carry the velocity term: ctrl = theta_target + kv/kp theta_dot_target
    (see :func:`deltaquad.sim.servo_ctrl`).
    """

    kp: float = param(10.0, "N m/rad", "assumed: ~25 Hz loop on the arm's ~4e-4 kg m^2 reflected inertia")
    kv: float = param(0.09, "N m s/rad", "assumed: damping ratio ~0.7 at kp")
    stall_torque: float = param(2.6, "N m", "RX-24F datasheet: 2.6 N m at 12 V")

    def __post_init__(self) -> None:
        for name in ("kp", "kv", "stall_torque"):
            check_finite_positive(self, name)


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo options of the plant. The defaults are the production settings measured in
    docs/dynamics.md (wrench within 2 % RMS of a 10 us run, loop closure < 0.1 mm)."""

    timestep: float = param(1e-3, "s", "docs/dynamics.md: production step, DESIGN.md physics at 1 kHz or finer")
    integrator: str = param("Euler", "-", "docs/dynamics.md: semi-implicit Euler, cheapest that meets the targets")
    solver: str = param("Newton", "-", "docs/dynamics.md: converges in 1-3 iterations on this small model")
    iterations: int = param(20, "-", "MuJoCo's cap on solver iterations")
    tolerance: float = param(1e-10, "-", "docs/dynamics.md: tight enough that the loops close to < 0.1 mm")
    loop_timeconst: float = param(0.0, "s", "docs/dynamics.md: 0 = 2 timesteps, MuJoCo's stiffest stable choice")
    loop_impedance: float = param(0.9999, "-", "docs/dynamics.md: near-rigid loop-closure constraints")
    energy: bool = param(False, "-", "enable MuJoCo's energy computation (power-balance checks)")

    def __post_init__(self) -> None:
        check_finite_positive(self, "timestep")
        if self.integrator not in ("Euler", "implicitfast", "implicit", "RK4"):
            raise fail(self, "integrator", self.integrator, "one of Euler, implicitfast, implicit, RK4")
        if self.solver not in ("Newton", "CG", "PGS"):
            raise fail(self, "solver", self.solver, "one of Newton, CG, PGS")
        if not (isinstance(self.iterations, int) and self.iterations >= 1):
            raise fail(self, "iterations", self.iterations, "an integer >= 1")
        check_finite_positive(self, "tolerance")
        if check_finite(self, "loop_timeconst") < 0:
            raise fail(self, "loop_timeconst", self.loop_timeconst, ">= 0")
        imp = check_finite(self, "loop_impedance")
        if not 0 < imp < 1:
            raise fail(self, "loop_impedance", self.loop_impedance, "within (0, 1)")

    @property
    def solref_timeconst(self) -> float:
        """Constraint time constant actually used [s]: at least two timesteps (MuJoCo's rule)."""
        return max(self.loop_timeconst, 2 * self.timestep)
