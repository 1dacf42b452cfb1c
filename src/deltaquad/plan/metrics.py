"""Numbers that summarise one planning run (thesis section 6.2 figures).

Every value is a plain float, int, bool, str, list or None, so the dict can
be written as JSON.
"""

from __future__ import annotations

import numpy as np

from .mission import Mission
from .planner import REACHED, PlanResult


def arm_clearance(mission: Mission, result: PlanResult, every: int = 10, per_link: int = 11) -> float | None:
    """Smallest signed distance of the arm (points along each drawn link) to any
    obstacle, sampled every ``every`` steps, m; None without obstacles.

    The planner protects the body only (as the thesis does); this number shows
    where the arm itself passes the obstacle.
    """
    if not mission.obstacles:
        return None
    dim, arm = mission.arm.dim, mission.arm
    pts = []
    frac = np.linspace(0.0, 1.0, per_link)[:, None]
    for q in result.q[::every]:
        chain = q[:dim] + arm.chain(q[dim:])
        for a, b in zip(chain[:-1], chain[1:]):
            pts.append(a + frac * (b - a))
    pts = np.vstack(pts)
    return float(min(ob.obstacle.signed_distance(pts).min() for ob in mission.obstacles))


def mission_metrics(mission: Mission, result: PlanResult) -> dict:
    """Metrics of one run.

    ``reached`` (status == "reached": position and configuration task met,
    no collision); ``status``, ``unmet``, ``winner``, ``reason``;
    ``final_error`` m (‖x_d − x‖ at the end); ``final_configuration_error_rad``
    (max |q_a,d − q_a| against the mission's configuration task, None if it has
    none); ``min_obstacle_clearance`` m (body, exact signed distance; None
    without obstacles); ``min_arm_clearance`` m; ``collision``;
    ``arm_joint_travel_rad`` = Σ_i ∫|q̇_a,i| dt; ``quad_travel`` m = ∫‖ṡ‖ dt;
    ``arm_share``: fraction of the end-effector path supplied by the arm,
    ∫‖J q̇_a‖dt / (∫‖J q̇_a‖dt + ∫‖ṡ‖dt); ``arm_share_until_limits``: the same
    up to the first step with a joint-limit constraint active;
    ``steps``; ``duration_s``; ``relaxed_at_s`` (time the configuration task
    was dropped, or None).
    """
    dim = mission.arm.dim
    q, x = result.q, result.x
    ds = np.linalg.norm(np.diff(q[:, :dim], axis=0), axis=1)
    # End-effector displacement not explained by the body: the arm's part, J q̇_a dt.
    da = np.linalg.norm(np.diff(x, axis=0) - np.diff(q[:, :dim], axis=0), axis=1)
    first_limit = next(
        (k for k, names in enumerate(result.active) if any(n.startswith("joint_limit") for n in names)),
        len(result.active),
    )

    def share(k: int) -> float:
        tot = da[:k].sum() + ds[:k].sum()
        return float(da[:k].sum() / tot) if tot > 0 else 0.0

    relaxed_at = next((t for t, text in result.events if "dropped" in text), None)
    clearance = None if not mission.obstacles else float(np.min(result.body_clearance))
    return {
        "reached": result.status == REACHED,
        "status": result.status,
        "unmet": list(result.unmet),
        "winner": result.winner,
        "reason": result.reason,
        "final_error": float(result.position_error),
        "final_configuration_error_rad": (
            None if result.configuration_error is None else float(result.configuration_error)
        ),
        "min_obstacle_clearance": clearance,
        "min_arm_clearance": arm_clearance(mission, result),
        "collision": bool(result.collision),
        "arm_joint_travel_rad": float(np.abs(np.diff(q[:, dim:], axis=0)).sum()),
        "quad_travel": float(ds.sum()),
        "arm_share": share(len(ds)),
        "arm_share_until_limits": share(first_limit),
        "steps": int(result.steps),
        "duration_s": float(result.t[-1]),
        "relaxed_at_s": None if relaxed_at is None else float(relaxed_at),
    }
