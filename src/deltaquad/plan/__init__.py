"""Redundancy-resolution planner for aerial manipulators (thesis ch. 5).

Plans joint-space trajectories q(t) = (s, q_a) of a quadcopter (position s)
carrying an arm (joints q_a) so that the end-effector x = s + p(q_a) reaches a
goal, with damping, joint-limit and obstacle potentials, actuation weights and
an additional configuration task (thesis eq. 5.2-5.13). Pure numpy/scipy; the
Delta adapter (:mod:`deltaquad.plan.delta_arm`) wraps the core's kinematics, the
retiming (:mod:`deltaquad.plan.retime`) turns a plan into a flight reference and
:mod:`deltaquad.plan.pick_scenario` reads a 3-D pick mission. The thesis' planar
examples and the shelf pick are studies (:mod:`deltaquad.studies`).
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
from .scenario import load_mission
from .step import resolve_step, sat, weighted_step
from .weights import ActuationWeights, ConstantWeights, MovingMassWeights, unified_mass_matrix

__all__ = [
    "ArmModel", "MassModel", "PlanarTwoLink", "SoftConstraint", "buffer_weight",
    "mission_metrics", "ConfigurationTask", "JointLimitPotential", "Mission",
    "ObstacleAvoidance", "PositionTask", "Settings", "Box", "Obstacle", "SineCurve",
    "INFEASIBLE", "REACHED", "RELAXED", "PlanResult", "plan",
    "load_mission", "resolve_step", "sat", "weighted_step",
    "ActuationWeights", "ConstantWeights", "MovingMassWeights", "unified_mass_matrix",
]
