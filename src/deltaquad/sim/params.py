"""Parameters of the MuJoCo plant that are neither the arm's
(:class:`~deltaquad.DeltaGeometry`, :class:`~deltaquad.DeltaInertia`,
:class:`~deltaquad.SerialArm`) nor the airframe's (:class:`~deltaquad.QuadParams`):
the servo position loop and the physics options. A unit and a source on every field.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..params import check_finite, check_finite_positive, fail, param
from .servo import STALL_TORQUE



#: The flight plant's physics step [s] (the scenario's ``physics.timestep`` default): the
#: fastest setting whose arm reaction stays within 2 % RMS of the fine-step truth
#: (docs/simulator.md, "Representation and step"; deltaquad.studies.dynamics.representation).
PLANT_TIMESTEP = 2e-3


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
    stall_torque: float = param(STALL_TORQUE, "N m", "RX-24F datasheet: 2.6 N m at 12 V")

    def __post_init__(self) -> None:
        for name in ("kp", "kv", "stall_torque"):
            check_finite_positive(self, name)


@dataclass(frozen=True)
class PhysicsOptions:
    """MuJoCo options of the plant. The defaults are the validation stand's settings measured
    in docs/dynamics.md (wrench within 2 % RMS of a 10 us run, loop closure < 0.1 mm); the
    flight plant takes its step, integrator and Delta representation from the scenario's
    ``physics`` table (default step :data:`PLANT_TIMESTEP`)."""

    timestep: float = param(1e-3, "s", "docs/dynamics.md: the stand's step (the flight plant's: PLANT_TIMESTEP)")
    integrator: str = param("Euler", "-", "docs/dynamics.md: semi-implicit Euler, cheapest that meets the targets")
    solver: str = param("Newton", "-", "docs/dynamics.md: converges in 1-3 iterations on this small model")
    iterations: int = param(20, "-", "MuJoCo's cap on solver iterations")
    tolerance: float = param(1e-10, "-", "docs/dynamics.md: tight enough that the loops close to < 0.1 mm")
    loop_timeconst: float = param(0.0, "s", "docs/dynamics.md: 0 = 2 timesteps, MuJoCo's stiffest stable choice")
    loop_impedance: float = param(0.9999, "-", "docs/dynamics.md: near-rigid loop-closure constraints")
    energy: bool = param(False, "-", "enable MuJoCo's energy computation (power-balance checks)")
    islands: bool = param(False, "-", "measured (docs/simulator.md): MuJoCo's constraint-island discovery costs "
                          "~9 % of a step on this one-robot scene and changes no result; off")
    delta_model: str = param("rods", "-", "docs/dynamics.md, Representations: one rod per parallelogram, "
                             "platform on slides (pairs: both rods, the fine model; lumped: no rod bodies)")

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
        if not isinstance(self.islands, bool):
            raise fail(self, "islands", self.islands, "true or false")
        if self.delta_model not in ("pairs", "rods", "lumped"):
            raise fail(self, "delta_model", self.delta_model, "one of pairs, rods, lumped")
        imp = check_finite(self, "loop_impedance")
        if not 0 < imp < 1:
            raise fail(self, "loop_impedance", self.loop_impedance, "within (0, 1)")

    @property
    def solref_timeconst(self) -> float:
        """Constraint time constant actually used [s]: at least two timesteps (MuJoCo's rule)."""
        return max(self.loop_timeconst, 2 * self.timestep)
