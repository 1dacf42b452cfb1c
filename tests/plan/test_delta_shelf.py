"""3-D reuse: the Delta adapter with a box shelf; the body is kept out and the verdict names the shelf."""

import numpy as np
import pytest

pytest.importorskip("deltaquad.geometry", reason="compiled core not available")

import deltaquad as dq  # noqa: E402
from deltaquad.plan import (  # noqa: E402
    Box,
    ConstantWeights,
    JointLimitPotential,
    Mission,
    ObstacleAvoidance,
    PositionTask,
    Settings,
    plan,
)
from deltaquad.plan.delta_arm import DeltaArm  # noqa: E402


def test_body_kept_out_of_shelf_and_blocker_named():
    arm = DeltaArm(dq.DeltaGeometry(), mount_B=(0.0, 0.0, -0.03))
    shelf = Box(center=[1.0, 0.0, 0.6], half=[0.1, 0.5, 0.6], name="shelf")
    # Start behind the shelf, goal in front of it: the straight way goes through it.
    mission = Mission(
        arm=arm, body_start=[1.6, 0.6, 0.6], joints_start=np.deg2rad([30, 30, 30]),
        position=PositionTask(goal=[0.4, 0.3, 0.4], gain=2.0, speed_limit=0.5, weight=2.0),
        actuation=ConstantWeights(np.ones(6)), joint_limits=JointLimitPotential(),
        obstacles=(ObstacleAvoidance(shelf, influence=0.2, repel_gain=2.0, rate_limit=0.5),),
        settings=Settings(dt=0.01, t_max=30.0, damping=0.1),
    )
    free = plan(Mission(**{**mission.__dict__, "obstacles": ()}))
    assert free.status == "reached"
    assert shelf.signed_distance(free.q[:, :3]).min() < -0.05  # would fly through the shelf
    r = plan(mission)
    assert not r.collision and r.body_clearance.min() > 0.1
    # A reactive planner has no way round a wall met head-on: it stops and says why.
    assert r.status == "infeasible" and r.winner == "obstacle:shelf"
    assert "obstacle:shelf blocks the position task" in r.reason
