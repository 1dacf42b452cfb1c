"""Planner loop: determinism, validation, stop conditions."""

import tomllib

import numpy as np
import pytest

from deltaquad.plan import ConstantWeights, Mission, PlanarTwoLink, PositionTask, Settings, plan
from deltaquad.studies.planar.experiment import default_scenario_dir
from deltaquad.plan.scenario import load_mission, mission_from_dict

SCEN = default_scenario_dir()


def test_same_inputs_same_trajectory_bit_for_bit():
    a = plan(load_mission(SCEN / "fig6_13.toml", quick=True))
    b = plan(load_mission(SCEN / "fig6_13.toml", quick=True))
    assert a.q.tobytes() == b.q.tobytes() and a.qdot.tobytes() == b.qdot.tobytes()
    assert a.status == b.status and a.reason == b.reason


def _mission(**kw):
    arm = PlanarTwoLink(joint_min=np.deg2rad([30, 30]), joint_max=np.deg2rad([150, 150]))
    base = dict(arm=arm, body_start=[0.0, 0.0], joints_start=np.deg2rad([120, 60]),
                position=PositionTask(goal=[-2.0, 4.0]), actuation=ConstantWeights([1, 1, 1, 1]),
                settings=Settings(dt=0.005, t_max=5.0))
    base.update(kw)
    return Mission(**base)


def test_reachable_goal_is_reached_to_tolerance():
    r = plan(_mission())
    assert r.status == "reached" and r.position_error <= 1e-3
    np.testing.assert_allclose(r.x[-1], [-2.0, 4.0], atol=1e-3)
    # x = s + p(q_a) along the whole run (eq. 5.2)
    arm = PlanarTwoLink()
    np.testing.assert_allclose(r.x[::50], r.q[::50, :2] + np.array([arm.position(q) for q in r.q[::50, 2:]]))


def test_time_limit_gives_infeasible():
    r = plan(_mission(position=PositionTask(goal=[-200.0, 4.0]), settings=Settings(dt=0.01, t_max=1.0)))
    assert r.status == "infeasible" and r.unmet == ("position",)
    assert "time limit" in r.reason


def test_rate_limit_respected():
    r = plan(_mission(settings=Settings(dt=0.005, t_max=5.0, rate_max=[0.5, 0.5, 0.2, 0.2])))
    assert np.all(np.abs(r.qdot) <= np.array([0.5, 0.5, 0.2, 0.2]) + 1e-12)
    assert r.status == "reached"


def test_bad_missions_raise():
    with pytest.raises(ValueError, match="goal"):
        _mission(position=PositionTask(goal=[0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="dt"):
        Settings(dt=-1.0)
    with pytest.raises(ValueError, match="joints_start"):
        _mission(joints_start=[1.0])
    data = tomllib.loads((SCEN / "fig6_11.toml").read_text())
    data["position"]["gian"] = 5.0
    with pytest.raises(ValueError, match="gian"):
        mission_from_dict(data)


def test_public_functions_documented():
    import inspect

    import deltaquad.plan as P

    for name in P.__all__:
        obj = getattr(P, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
