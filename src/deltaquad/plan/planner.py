"""The planning loop of thesis ch. 5 (Appendix D's algorithm, re-derived).

At each step k, with q = (s, q_a):

    x      = s + p(q_a)                                       eq. 5.2
    ẋ      = sat(k_x (x_d − x), δ)                            eq. 5.4
    q̇_T    = sat(k_q (q_a,d − q_a), ζ)                        eq. 5.13
    q̇      = eq. 5.10 with one-sided joint-limit and obstacle rows (eq. 5.7)
    q     ← q + dt q̇                                          (explicit Euler)

Stop: when every active task is met (reached), or after a stall (all rates
below ``stall_rate`` for ``stall_time``) or at ``t_max``. With
``relax_on_stall`` a stall with the configuration task unmet drops that task
(the lowest priority) and the run goes on. The result says reached / relaxed
/ infeasible, which tasks are unmet, which constraint won, and why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .mission import Mission
from .step import (
    configuration_jacobian,
    configuration_task_velocity,
    limit_rates,
    position_task_velocity,
    resolve_step,
    unified_jacobian,
    weighted_step,
)
from .constraints import (
    SoftConstraint,
    joint_limit_constraints,
    margin_constraints,
    obstacle_constraint,
)

REACHED = "reached"
RELAXED = "relaxed"
INFEASIBLE = "infeasible"


@dataclass(eq=False)
class PlanResult:
    """Trajectory and verdict of one planning run.

    Arrays (N = steps + 1 samples): ``t`` (N,) s, ``q`` (N, m) unified
    coordinates (m, rad), ``x`` (N, dim) end-effector m, ``body_clearance``
    (N,) m, the smallest signed distance of the body to any obstacle (inf if
    none); ``qdot`` (N − 1, m) the applied rates.
    ``status``: "reached" (every task met), "relaxed" (position met, a
    lower-priority task dropped or unmet) or "infeasible" (position not met,
    or a collision). ``unmet``: names of unmet tasks/constraints; ``winner``:
    the constraint (or task) that held when a task was given up; ``reason``:
    a sentence; ``events``: (t, text) log; ``active``: names of the active
    constraints at each step.
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    qdot: np.ndarray
    body_clearance: np.ndarray
    status: str
    unmet: tuple[str, ...]
    winner: str | None
    reason: str
    position_error: float
    configuration_error: float | None
    collision: bool
    events: list[tuple[float, str]] = field(default_factory=list)
    active: list[tuple[str, ...]] = field(default_factory=list)

    @property
    def steps(self) -> int:
        """Number of integration steps taken."""
        return int(self.qdot.shape[0])


def _constraints(mission: Mission, q: np.ndarray) -> list[SoftConstraint]:
    """Joint-limit and arm-limit (eq. 5.7) and obstacle rows active near q."""
    arm, dim = mission.arm, mission.arm.dim
    out: list[SoftConstraint] = []
    if mission.joint_limits is not None:
        jl = mission.joint_limits
        out += joint_limit_constraints(
            q[dim:], arm.joint_min, arm.joint_max, dim, jl.buffer, jl.weight,
            jl.return_gain, jl.rate_limit,
        )
    if mission.arm_limits is not None:
        al = mission.arm_limits
        out += margin_constraints(arm.limit_margins(q[dim:], al.buffer), dim, al.buffer, al.weight,
                                  al.return_gain, al.rate_limit)
    body_jac = np.hstack([np.eye(dim), np.zeros((dim, arm.n_joints))])
    for ob in mission.obstacles:
        c = obstacle_constraint(
            ob.obstacle, q[:dim], body_jac, ob.influence, ob.weight, ob.repel_gain, ob.rate_limit
        )
        if c is not None:
            out.append(c)
    return out


def body_clearance(mission: Mission, s: np.ndarray) -> np.ndarray:
    """Smallest signed distance from body positions s (N, dim) to the obstacles, m."""
    s = np.atleast_2d(np.asarray(s, float))
    if not mission.obstacles:
        return np.full(s.shape[0], np.inf)
    return np.min([ob.obstacle.signed_distance(s) for ob in mission.obstacles], axis=0)


def _step(mission: Mission, q: np.ndarray, config_on: bool, exclude: object = None):
    """One planner step at q (eq. 5.4, 5.13, 5.10 with the one-sided constraints).

    Returns (q̇ before rate limiting, active constraints, the step's terms).
    ``exclude`` drops one active constraint (by identity) or the configuration
    task ("configuration") and re-solves: used to attribute a stall.
    """
    arm, st, pos, cfg = mission.arm, mission.settings, mission.position, mission.configuration
    dim, n = arm.dim, arm.n_joints
    qa = q[dim:]
    x = q[:dim] + arm.position(qa)
    terms = dict(J_u=unified_jacobian(arm.jacobian(qa)), W=np.diag(pos.weight),
                 xdot=position_task_velocity(pos.goal, x, pos.gain, pos.speed_limit),
                 W_A=mission.actuation.matrix(q))
    if config_on and exclude != "configuration":
        terms.update(J_T=configuration_jacobian(dim, n), W_T=np.diag(cfg.weight),
                     qdot_T=configuration_task_velocity(cfg.target, qa, cfg.gain, cfg.rate_limit))
    candidates = _constraints(mission, q)
    qdot, active = resolve_step(
        terms["J_u"], terms["xdot"], terms["W"], terms["W_A"], st.damping, candidates,
        terms.get("J_T"), terms.get("W_T"), terms.get("qdot_T"), check=False,
    )
    if exclude is not None and exclude != "configuration":
        active = [c for c in active if c.name != exclude]
        qdot = weighted_step(terms["J_u"], terms["xdot"], terms["W"], terms["W_A"], st.damping,
                             terms.get("J_T"), terms.get("W_T"), terms.get("qdot_T"), active,
                             check=False)
    return qdot, active, terms


def blocking(mission: Mission, q: np.ndarray, config_on: bool, task: str) -> str | None:
    """Name of what keeps ``task`` ("position" or "configuration") from progressing at q.

    For each active constraint (and, for the position task, the configuration
    task) re-solve the step without it; the one whose removal most reduces the
    task's residual ‖J q̇ − (desired rate)‖ is the winner. None if removing
    nothing helps.
    """
    cfg = mission.configuration
    if task == "configuration" and cfg is None:
        raise ValueError("mission has no configuration task")
    dim, n = mission.arm.dim, mission.arm.n_joints
    probe_cfg = config_on or task == "configuration"
    qdot, active, terms = _step(mission, q, probe_cfg)
    J_T = configuration_jacobian(dim, n)
    qdot_T = (configuration_task_velocity(cfg.target, q[dim:], cfg.gain, cfg.rate_limit)
              if cfg is not None else None)

    def residual(qd: np.ndarray) -> float:
        if task == "position":
            return float(np.linalg.norm(terms["J_u"] @ qd - terms["xdot"]))
        return float(np.linalg.norm(J_T @ qd - qdot_T))

    base = residual(qdot)
    options = [c.name for c in active] + (["configuration"] if task == "position" and config_on else [])
    best, gain = None, 1e-9 * (1.0 + base)
    for name in dict.fromkeys(options):
        g = base - residual(_step(mission, q, probe_cfg, exclude=name)[0])
        if g > gain:
            best, gain = name, g
    return best


def plan(mission: Mission) -> PlanResult:
    """Run the planner on ``mission`` and classify the outcome (see module doc)."""
    arm, st, pos = mission.arm, mission.settings, mission.position
    dim, n = arm.dim, arm.n_joints
    m = dim + n
    cfg = mission.configuration
    rate_max = st.rate_max
    # Validate the weights once (the step then skips the checks).
    W_A0 = mission.actuation.matrix(mission.q_start)
    if W_A0.shape != (m, m) or np.linalg.eigvalsh(W_A0).min() <= 0:
        raise ValueError(f"actuation weights W_A must be ({m}, {m}) positive definite")

    n_max = int(round(st.t_max / st.dt))
    q = mission.q_start.copy()
    qs, xs, qdots, actives = [q.copy()], [q[:dim] + arm.position(q[dim:])], [], []
    events: list[tuple[float, str]] = []
    config_on = cfg is not None
    dropped_by: str | None = None
    stall_steps, stall_limit = 0, max(1, int(round(st.stall_time / st.dt)))
    ending = "time"
    for k in range(n_max):
        t = k * st.dt
        qa, x = q[dim:], xs[-1]
        pos_met = np.linalg.norm(pos.goal - x) <= pos.tolerance
        cfg_met = (not config_on) or np.max(np.abs(cfg.target - qa)) <= cfg.tolerance
        if pos_met and cfg_met:
            ending = "met"
            break
        qdot, active, _ = _step(mission, q, config_on)
        if rate_max is not None:
            qdot, _ = limit_rates(qdot, rate_max)
        if not np.all(np.isfinite(qdot)):
            raise FloatingPointError(f"non-finite rate at t = {t:.4f} s, q = {q}")
        stall_steps = stall_steps + 1 if np.max(np.abs(qdot)) < st.stall_rate else 0
        if stall_steps >= stall_limit:
            if config_on and st.relax_on_stall and not cfg_met:
                dropped_by = blocking(mission, q, True, "configuration") or "position"
                config_on = False
                stall_steps = 0
                events.append((t, f"stall: configuration task dropped (blocked by {dropped_by})"))
            else:
                ending = "stall"
                events.append((t, "stall"))
                break
        q = q + st.dt * qdot
        qs.append(q.copy())
        xs.append(q[:dim] + arm.position(q[dim:]))
        qdots.append(qdot)
        actives.append(tuple(c.name for c in active))

    q_arr, x_arr = np.array(qs), np.array(xs)
    t_arr = st.dt * np.arange(q_arr.shape[0])
    clearance = body_clearance(mission, q_arr[:, :dim])
    return _verdict(
        mission, t_arr, q_arr, x_arr, np.array(qdots).reshape(-1, m), clearance,
        ending, config_on, dropped_by, events, actives,
    )


def _verdict(mission, t, q, x, qdot, clearance, ending, config_on, dropped_by,
             events, actives) -> PlanResult:
    """Classify a finished run (reached / relaxed / infeasible) and explain it."""
    pos, cfg, dim = mission.position, mission.configuration, mission.arm.dim
    pos_err = float(np.linalg.norm(pos.goal - x[-1]))
    cfg_err = None if cfg is None else float(np.max(np.abs(cfg.target - q[-1, dim:])))
    pos_met = pos_err <= pos.tolerance
    cfg_met = cfg is None or cfg_err <= cfg.tolerance
    collision = bool(np.min(clearance) < 0)
    unmet = []
    if not pos_met:
        unmet.append("position")
    if not cfg_met:
        unmet.append("configuration")
    if collision:
        unmet.append("obstacle")
    how = {"met": "remaining tasks met" if dropped_by else "all tasks met", "stall": "planner stalled",
           "time": f"time limit {mission.settings.t_max} s"}[ending]
    if collision:
        status, winner = INFEASIBLE, None
        reason = (f"collision: body clearance reached {np.min(clearance):.3g} m; the obstacle "
                  "constraint lost")
    elif pos_met and cfg_met:
        status, winner = REACHED, None
        reason = f"{how}: position error {pos_err:.3g} m" + (
            "" if cfg is None else f", configuration error {cfg_err:.3g} rad")
    elif pos_met:
        status = RELAXED
        winner = dropped_by or blocking(mission, q[-1], config_on, "configuration") or "position"
        verb = "dropped after a stall" if dropped_by else "left unmet"
        reason = (f"{how}: position met (error {pos_err:.3g} m); configuration task {verb} "
                  f"(error {cfg_err:.3g} rad) because {winner} has priority")
    else:
        status = INFEASIBLE
        winner = blocking(mission, q[-1], config_on, "position")
        if winner == "configuration":
            behind = blocking(mission, q[-1], True, "configuration")
            why = "the configuration task outweighs the position task" + (
                f", and {behind} blocks the configuration task" if behind else "")
        elif winner is not None:
            why = f"{winner} blocks the position task"
        else:
            why = "no constraint blocks it: too little time, or out of reach"
        reason = f"{how}: position error {pos_err:.3g} m; {why}"
    return PlanResult(
        t=t, q=q, x=x, qdot=qdot, body_clearance=clearance, status=status,
        unmet=tuple(unmet), winner=winner, reason=reason, position_error=pos_err,
        configuration_error=cfg_err, collision=collision, events=events, active=actives,
    )
