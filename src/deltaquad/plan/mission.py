"""Mission description for the redundancy-resolution planner (thesis ch. 5).

A :class:`Mission` is data only: the arm, the start, the tasks with their
weights and gains, the constraints and the run settings. Units SI, angles in
rad (degrees only in the scenario files, converted by ``scenario.py``).
Task priority, highest first: obstacles, joint limits, position task,
configuration task. Relaxation drops the lowest-priority unmet task.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .arm import ArmModel, LimitModel
from .obstacle import Obstacle
from .weights import ActuationWeights


def _vec(name: str, value, size: int | None = None, positive: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.ndim != 1 or (size is not None and v.shape != (size,)):
        raise ValueError(f"{name} has shape {v.shape}, expected ({size},)")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} = {v} is not finite")
    if positive and not np.all(v > 0):
        raise ValueError(f"{name} = {v} must be > 0")
    return v


def _positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value} must be finite and > 0")
    return float(value)


@dataclass(frozen=True, eq=False)
class PositionTask:
    """End-effector goal (eq. 5.4): x_d (dim,) m, gain k_x 1/s, speed bound δ m/s,
    task weight W (dim,) diagonal, tolerance m (met when ‖x_d − x‖ ≤ tolerance)."""

    goal: np.ndarray
    gain: float = 5.0
    speed_limit: float = 3.0
    weight: np.ndarray | float = 2.0
    tolerance: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "goal", _vec("goal", self.goal))
        dim = self.goal.shape[0]
        w = np.broadcast_to(np.asarray(self.weight, float), (dim,)).copy()
        object.__setattr__(self, "weight", _vec("position weight", w, dim, positive=True))
        for name in ("gain", "speed_limit", "tolerance"):
            _positive(f"position {name}", getattr(self, name))


@dataclass(frozen=True, eq=False)
class ConfigurationTask:
    """Desired arm configuration (eq. 5.10–5.13): q_a,d (n,) rad, gain k_q 1/s,
    joint-rate bound ζ rad/s, weight W_T (n,) diagonal (eq. 5.11), tolerance rad
    (met when max_i |q_a,d,i − q_a,i| ≤ tolerance)."""

    target: np.ndarray
    gain: float = 5.0
    rate_limit: float = 10.0
    weight: np.ndarray | float = 50.0
    tolerance: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", _vec("configuration target", self.target))
        n = self.target.shape[0]
        w = np.broadcast_to(np.asarray(self.weight, float), (n,)).copy()
        object.__setattr__(self, "weight", _vec("configuration weight", w, n, positive=True))
        for name in ("gain", "rate_limit", "tolerance"):
            _positive(f"configuration {name}", getattr(self, name))


@dataclass(frozen=True)
class JointLimitPotential:
    """Joint-limit potential (eq. 5.7): buffer width rad, peak weight, the gain
    (1/s) and rate bound (rad/s) that push a joint back once past its limit."""

    buffer: float = np.deg2rad(10.0)
    weight: float = 5000.0
    return_gain: float = 5.0
    rate_limit: float = 1.0

    def __post_init__(self) -> None:
        for name in ("buffer", "weight", "return_gain", "rate_limit"):
            _positive(f"joint-limit {name}", getattr(self, name))


@dataclass(frozen=True, eq=False)
class ObstacleAvoidance:
    """Keep the quadcopter body out of ``obstacle`` (sec. 5.5 (ii)).

    ``influence`` ρ m: the region of influence d < ρ; ``weight`` peak weight;
    ``repel_gain`` k_o 1/s and ``rate_limit`` m/s of the outward rate b(d).
    """

    obstacle: Obstacle
    influence: float = 1.5
    weight: float = 5000.0
    repel_gain: float = 5.0
    rate_limit: float = 3.0

    def __post_init__(self) -> None:
        for name in ("influence", "weight", "repel_gain", "rate_limit"):
            _positive(f"obstacle {name}", getattr(self, name))


@dataclass(frozen=True, eq=False)
class Settings:
    """Run settings: time step dt s, horizon t_max s, damping λ (eq. 5.5),
    per-coordinate rate bounds (m,) (m/s, rad/s; None = no bound), stall
    detection (all |q̇_i| < stall_rate for stall_time s) and whether a stall
    drops the configuration task (relaxation)."""

    dt: float = 1e-3
    t_max: float = 7.0
    damping: float = 0.75
    rate_max: np.ndarray | None = None
    stall_rate: float = 1e-3
    stall_time: float = 0.2
    relax_on_stall: bool = False

    def __post_init__(self) -> None:
        for name in ("dt", "t_max", "damping", "stall_rate", "stall_time"):
            _positive(name, getattr(self, name))
        if self.dt > self.t_max:
            raise ValueError(f"dt = {self.dt} s exceeds t_max = {self.t_max} s")
        if self.rate_max is not None:
            object.__setattr__(self, "rate_max", _vec("rate_max", self.rate_max, positive=True))


@dataclass(frozen=True, eq=False)
class Mission:
    """Everything the planner needs for one run (thesis Problem 5.1).

    ``joint_limits``: the potential on the box limits joint_min/max (eq. 5.7);
    ``arm_limits``: the same kind of potential on the arm's extra limits
    (:class:`~deltaquad.plan.arm.LimitModel`, e.g. the Delta's passive joints;
    buffer and rates in the margins' unit, rad).
    """

    arm: ArmModel
    body_start: np.ndarray
    joints_start: np.ndarray
    position: PositionTask
    actuation: ActuationWeights
    configuration: ConfigurationTask | None = None
    joint_limits: JointLimitPotential | None = None
    arm_limits: JointLimitPotential | None = None
    obstacles: tuple[ObstacleAvoidance, ...] = ()
    settings: Settings = field(default_factory=Settings)
    name: str = "mission"
    title: str = ""

    def __post_init__(self) -> None:
        dim, n = self.arm.dim, self.arm.n_joints
        object.__setattr__(self, "body_start", _vec("body_start", self.body_start, dim))
        object.__setattr__(self, "joints_start", _vec("joints_start", self.joints_start, n))
        if self.position.goal.shape != (dim,):
            raise ValueError(f"goal has shape {self.position.goal.shape}, arm works in {dim}-D")
        if self.configuration is not None and self.configuration.target.shape != (n,):
            raise ValueError(
                f"configuration target has shape {self.configuration.target.shape}, arm has {n} joints"
            )
        for ob in self.obstacles:
            if ob.obstacle.dim != dim:
                raise ValueError(f"obstacle {ob.obstacle.name} is {ob.obstacle.dim}-D, arm {dim}-D")
        rm = self.settings.rate_max
        if rm is not None and rm.shape != (dim + n,):
            raise ValueError(f"rate_max has shape {rm.shape}, expected ({dim + n},)")
        if self.arm_limits is not None and not isinstance(self.arm, LimitModel):
            raise ValueError(f"arm_limits given but {type(self.arm).__name__} has no limit_margins()")
        object.__setattr__(self, "obstacles", tuple(self.obstacles))

    @property
    def q_start(self) -> np.ndarray:
        """Unified start q = (s, q_a)."""
        return np.concatenate([self.body_start, self.joints_start])
