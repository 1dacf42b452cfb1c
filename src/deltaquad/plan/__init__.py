"""Redundancy-resolution planner for aerial manipulators (thesis ch. 5).

Plans joint-space trajectories q(t) = (s, q_a) of a quadcopter (position s)
carrying an arm (joints q_a) so that the end-effector x = s + p(q_a) reaches a
goal, with damping, joint-limit and obstacle potentials, actuation weights and
an additional configuration task (thesis eq. 5.2–5.13), and reproduces thesis
section 6.2 (fig. 6.11–6.15). Pure numpy/scipy; no compiled extension needed
(the Delta adapter, :mod:`deltaquad.plan.delta_arm`, wraps the core's
kinematics and is imported on demand, as is the 3-D shelf pick,
:func:`pick_shelf` / :func:`pick_reference`, built on it).
"""

from .arm import ArmModel, MassModel, PlanarTwoLink
from .constraints import SoftConstraint, buffer_weight
from .metrics import mission_metrics
from .mission import (
    ConfigurationTask,
    JointLimitPotential,
    Mission,
    ObstacleAvoidance,
    PositionTask,
    Settings,
)
from .obstacle import Box, Obstacle, SineCurve
from .planner import INFEASIBLE, REACHED, RELAXED, PlanResult, plan
from .reproduce import reproduce_6_2, run_scenario
from .scenario import load_mission
from .step import resolve_step, sat, weighted_step
from .weights import ActuationWeights, ConstantWeights, MovingMassWeights, unified_mass_matrix



def pick_shelf(out_dir, quick: bool = False) -> dict:
    """The 3-D shelf pick (``scenarios/pick_shelf.toml``): plan, 100 Hz flight reference,
    figure and metrics into out_dir; returns the metrics (see :mod:`deltaquad.plan.pick`)."""
    from .pick import pick_shelf as _pick_shelf

    return _pick_shelf(out_dir, quick)


def pick_reference():
    """The shelf pick's flight reference (:class:`deltaquad.plan.retime.FlightReference`)."""
    from .pick import pick_reference as _pick_reference

    return _pick_reference()


def fly_pick_shelf(out_dir, quick: bool = False) -> dict:
    """The shelf pick flown in the MuJoCo simulator (``scenarios/pick_shelf_flight.toml``):
    end-effector error at the goal, clearance to the shelf, contacts, figure and metrics
    into out_dir; returns the metrics (see :mod:`deltaquad.plan.pick_flight`)."""
    from .pick_flight import fly_pick_shelf as _fly

    return _fly(out_dir, quick)


__all__ = [
    "pick_shelf", "pick_reference", "fly_pick_shelf",
    "ArmModel", "MassModel", "PlanarTwoLink", "SoftConstraint", "buffer_weight",
    "mission_metrics", "ConfigurationTask", "JointLimitPotential", "Mission",
    "ObstacleAvoidance", "PositionTask", "Settings", "Box", "Obstacle", "SineCurve",
    "INFEASIBLE", "REACHED", "RELAXED", "PlanResult", "plan", "reproduce_6_2",
    "run_scenario", "load_mission", "resolve_step", "sat", "weighted_step",
    "ActuationWeights", "ConstantWeights", "MovingMassWeights", "unified_mass_matrix",
]
