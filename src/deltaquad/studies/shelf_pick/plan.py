"""The 3-D shelf pick planned: the mission with and without the shelf term, its flight
reference, and the numbers that judge them.

:func:`run_pick` plans ``scenarios/pick_shelf.toml`` (thesis eq. 5.2-5.13 with the Delta's
actuated and passive limits, the shelf's clearance zone and kinetic-energy weights from the
real masses), plans it again without the obstacle term (to show the shelf matters) and
retimes the plan into a 100 Hz flight reference (:func:`deltaquad.plan.pick_scenario.flight_reference`);
:func:`pick_metrics` re-checks clearance and limits on the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deltaquad.plan.pick_scenario import PickScenario, flight_reference, load_pick
from deltaquad.plan.planner import REACHED, PlanResult, plan
from deltaquad.plan.retime import FlightReference


@dataclass(frozen=True, eq=False)
class PickRun:
    """Scenario, plan, plan without the obstacle term, and the flight reference."""

    scenario: PickScenario
    result: PlanResult
    free: PlanResult
    reference: FlightReference


def run_pick(scenario: PickScenario | None = None) -> PickRun:
    """Plan the pick (with and without the shelf term) and retime it; deterministic."""
    sc = scenario if scenario is not None else load_pick()
    result = plan(sc.mission)
    free = plan(sc.mission_free)
    return PickRun(sc, result, free, flight_reference(sc, result))


def arm_clearance(sc: PickScenario, s: np.ndarray, theta: np.ndarray, per_link: int = 8) -> np.ndarray:
    """Smallest distance from the arm (upper arms, lower links, platform) to the shelf box, (N,) m.

    Points sampled every 1/``per_link`` of each link from ``DeltaArm.links``.
    """
    pts = sc.arm.links(theta) + np.asarray(s, float)[:, None, None, :]       # (N, 3, 3, 3)
    f = np.linspace(0.0, 1.0, per_link + 1)[:, None]
    segs = [pts[:, :, 0, None] + f * (pts[:, :, 1, None] - pts[:, :, 0, None]),
            pts[:, :, 1, None] + f * (pts[:, :, 2, None] - pts[:, :, 1, None])]
    allp = np.concatenate(segs, axis=2).reshape(len(s), -1, 3)
    d = sc.shelf.signed_distance(allp.reshape(-1, 3)).reshape(len(s), -1)
    return d.min(axis=1)


def _travel(x: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)))


def pick_metrics(run: PickRun) -> dict:
    """Numbers of the pick (SI; degrees where the key says so). Clearances of the quad are
    box-to-box gaps (rotor discs included), over the flight reference unless prefixed ``plan_``."""
    sc, r, free, ref = run.scenario, run.result, run.free, run.reference
    g, arm = sc.arm.geometry, sc.arm
    beta_ref = np.abs(arm.passive(ref.theta))
    beta_plan = np.abs(arm.passive(r.q[:, 3:]))
    theta_all = np.vstack([ref.theta, r.q[:, 3:]])
    acc = np.abs(np.hstack([ref.s_ddot_W, ref.theta_ddot])).max(axis=0)
    jerk = np.abs(np.gradient(np.hstack([ref.s_ddot_W, ref.theta_ddot]), ref.dt, axis=0)).max(axis=0)
    vel = np.abs(np.hstack([ref.s_dot_W, ref.theta_dot])).max(axis=0)
    W_A = sc.mission.actuation.matrix(sc.mission.q_start)
    return {
        "status": r.status,
        "reached": r.status == REACHED,
        "reason": r.reason,
        "final_error_m": float(r.position_error),
        "reference_final_error_m": float(np.linalg.norm(ref.x_W[-1] - sc.grasp)),
        "clearance_required_m": sc.margin,
        "min_clearance_m": float(sc.gap(ref.s_W).min()),
        "plan_min_clearance_m": float(sc.gap(r.q[:, :3]).min()),
        "min_zone_distance_m": float(sc.zone.signed_distance(ref.s_W).min()),
        "no_obstacle_status": free.status,
        "no_obstacle_min_clearance_m": float(sc.gap(free.q[:, :3]).min()),
        "no_obstacle_min_zone_distance_m": float(sc.zone.signed_distance(free.q[:, :3]).min()),
        "min_arm_clearance_m": float(arm_clearance(sc, ref.s_W, ref.theta).min()),
        "max_passive_deg": float(np.degrees(max(beta_ref.max(), beta_plan.max()))),
        "passive_limit_deg": float(np.degrees(g.passive_max)),
        "max_theta_deg": float(np.degrees(theta_all.max())),
        "min_theta_deg": float(np.degrees(theta_all.min())),
        "theta_limits_deg": [float(np.degrees(g.theta_min)), float(np.degrees(g.theta_max))],
        "quad_travel_m": _travel(ref.s_W),
        "arm_joint_travel_rad": float(np.sum(np.abs(np.diff(ref.theta, axis=0)))),
        "steps": r.steps,
        "plan_duration_s": float(r.t[-1]),
        "duration_s": float(ref.t[-1]),
        "rate_hz": ref.rate_hz,
        "smoothing_s": [float(v) for v in ref.smoothing_s],
        "max_vel": vel.tolist(), "bound_vel": ref.bound_vel.tolist(),
        "max_acc": acc.tolist(), "bound_acc": ref.bound_acc.tolist(),
        "max_jerk": jerk.tolist(), "bound_jerk": ref.bound_jerk.tolist(),
        "vehicle_mass_kg": float(W_A[0, 0]),
        "arm_moving_mass_kg": float(W_A[0, 0] - sc.quad.mass),
        "joint_weights_kg_m2": np.diag(W_A)[3:].tolist(),
        "grasp_W": sc.grasp.tolist(),
    }
