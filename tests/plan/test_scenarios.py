"""Thesis section 6.2: each mission's outcome, from the scenario files (quick variants)."""

import json
import re

import numpy as np
import pytest

from deltaquad.studies.planar.experiment import reproduce_6_2
from deltaquad.plan.arm import PlanarTwoLink
from deltaquad.plan.planner import body_clearance, plan
from deltaquad.studies.planar.experiment import FIGURES, default_scenario_dir
from deltaquad.plan.scenario import load_mission, mission_from_dict

SCEN = default_scenario_dir()


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("ch6_2")
    return d, reproduce_6_2(d, quick=True)


def test_outputs_written(out):
    d, metrics = out
    assert sorted(metrics) == sorted(FIGURES)
    for name in FIGURES.values():
        stem = name.removesuffix(".toml")
        for ext in ("png", "svg"):
            assert (d / f"{stem}.{ext}").stat().st_size > 10_000
    assert json.loads((d / "metrics_6_2.json").read_text()) == json.loads(json.dumps(metrics))
    for m in metrics.values():
        for key in ("reached", "final_error", "min_obstacle_clearance", "arm_joint_travel_rad",
                    "quad_travel", "steps"):
            assert key in m


def test_6_11_arm_preferred_without_weights(out):
    m = out[1]["6.11"]
    assert m["reached"] and m["final_error"] <= 1e-3
    # The arm supplies most of the end-effector motion until its joint limits engage ...
    assert m["arm_share_until_limits"] > 0.5
    # ... after which the body carries the rest (the goal is 11 m away, the arm reaches 5 m).
    assert m["arm_joint_travel_rad"] > 1.5


def test_6_12_weighted_arm_stays_put(out):
    m11, m12 = out[1]["6.11"], out[1]["6.12"]
    assert m12["reached"]
    assert m12["arm_joint_travel_rad"] <= 0.10 * m11["arm_joint_travel_rad"]
    assert m12["arm_share"] < 0.05
    # Physical kinetic-energy weights do the opposite: the arm is the cheap mover.
    assert m12["ke_reached"]
    assert m12["ke_arm_joint_travel_rad"] >= 0.9 * m11["arm_joint_travel_rad"]


def test_6_13_avoids_obstacle_and_arrives_extended(out):
    m = out[1]["6.13"]
    assert m["reached"] and m["status"] == "reached" and not m["collision"]
    assert m["min_obstacle_clearance"] > 0.5
    assert m["final_configuration_error_rad"] <= np.deg2rad(0.05)
    # The obstacle is really in the way: without its potential the body grazes the wave.
    mission = load_mission(SCEN / "fig6_13.toml", quick=True)
    free = plan(mission.__class__(**{**mission.__dict__, "obstacles": ()}))
    assert free.status == "reached"
    assert body_clearance(mission, free.q[:, :2]).min() < 0.05


def test_6_14_impossible_reports_configuration_unmet(out):
    m = out[1]["6.14"]
    assert not m["collision"] and m["min_obstacle_clearance"] > 0.5
    assert m["status"] == "relaxed" and not m["reached"]
    assert m["unmet"] == ["configuration"]
    assert m["winner"].startswith("obstacle")
    assert m["final_configuration_error_rad"] > 0.1 and m["relaxed_at_s"] is not None
    assert re.search("configuration task dropped", m["reason"])


def test_6_14_without_relaxation_is_infeasible():
    from deltaquad.scenarios import read

    data = read(SCEN / "fig6_14.toml")  # its base (fig6_13.toml) merged
    data["settings"]["relax_on_stall"] = False
    r = plan(mission_from_dict(data, quick=True))
    assert r.status == "infeasible" and not r.collision
    assert set(r.unmet) == {"position", "configuration"}
    # W_T = 50 > W = 2: the configuration task beats the position task, the obstacle beats both.
    assert r.winner == "configuration"
    assert "obstacle:sine_wave blocks the configuration task" in r.reason


def test_6_14_goal_premise():
    """The chosen goal: straight arm puts the body inside; a bent arm keeps it outside ρ."""
    mission = load_mission(SCEN / "fig6_14.toml")
    ob = mission.obstacles[0]
    goal = mission.position.goal
    straight = goal - mission.arm.position(mission.configuration.target)
    assert ob.obstacle.signed_distance(straight)[0] < -0.3
    th = np.deg2rad(np.linspace(40, 140, 61))
    arm: PlanarTwoLink = mission.arm
    best = max(ob.obstacle.signed_distance(goal - arm.position(np.array([a, b])))[0] for a in th for b in th)
    assert best > ob.influence


def test_6_15_relaxed_mission_reached(out):
    m = out[1]["6.15"]
    assert m["reached"] and not m["collision"] and m["min_obstacle_clearance"] > 0.5
    # Without the obstacle potential the body would cross the wave.
    mission = load_mission(SCEN / "fig6_15.toml", quick=True)
    free = plan(mission.__class__(**{**mission.__dict__, "obstacles": ()}))
    assert body_clearance(mission, free.q[:, :2]).min() < 0
