"""The plant's contact gate (SimConfig.contact_gate, plant/src/sim.cpp): MuJoCo's collision
pass is skipped on ticks where no two collision geoms can touch. Runs with contacts (a
payload dropped on the floor and on an obstacle box, an airframe that cannot lift off)
are the same bit for bit with the gate on and off, and the contacts happen; so are a fast
impact (a drop from 3.5 m, 8 m/s: 3.3 cm per two steps, past the gate's fixed 1 cm) and a
payload lifted off a table (a contact that ends, then skipped collision passes). The gate
skips the pass in hover, and its test grows with the speed (Sim.contacts_possible)."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from deltaquad.sim.controller import load_controller
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.plant import build_model, build_plant
from deltaquad.sim.port import STREAMS
from deltaquad.sim.runner import _run
from deltaquad.sim.scenario import load_scenario

HOVER = Path(__file__).resolve().parents[2] / "scenarios" / "hover.toml"
QUIET = ["trajectory.settle=0.0", "sensors.perfect=true",
         "controller.kind=ctf_l1"]


class Contacts:
    """Observer: how many of its samples (every 10 ms) see a contact; per sample, whether
    it does and the gate's count of skipped collision passes so far."""
    every_s = 0.01

    def __init__(self):
        self.seen = self.samples = 0
        self.trace = []  # (contact seen, gated ticks so far)

    def __call__(self, plant):
        self.samples += 1
        self.seen += plant.data.ncon > 0
        self.trace.append((plant.data.ncon > 0, plant.sim.state()["contact_gated_ticks"]))


def _fly(s, out, gate, boxes=()):
    model = build_model(s, boxes=boxes) if boxes else None
    plant = build_plant(s, model, contact_gate=gate)
    obs = Contacts()
    m = _run(s, plant, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller),
             out, False, False, obs, (), None)
    return m, obs


@pytest.mark.parametrize("case", ["payload_on_floor", "payload_on_box", "cannot_lift_off", "fast_impact",
                                  "lifted_off_box"])
def test_gate_changes_nothing_where_contacts_happen(tmp_path, case):
    over, boxes = {
        "payload_on_floor": (['arm="none"', 'payload.events=[{t = 0.2, action = "release"}]', "duration=2"], ()),
        # the Delta's payload released over a table 0.5 m high: sphere on box, not the floor
        "payload_on_box": (['payload.events=[{t = 0.2, action = "release"}]', "duration=1.5"],
                           [("table", (-0.3, -0.3, 0.0), (0.3, 0.3, 0.5))]),
        # rotors too weak to lift: the airframe and its arm sit on the floor (overloaded)
        "cannot_lift_off": (["duration=2", "vehicle.omega_max=500", "vehicle.omega_min=50"], ()),
        # released at 3.5 m: 0.84 s of fall, 8.1 m/s at the floor
        "fast_impact": (['arm="none"', "trajectory.vehicle.position=[0.0, 0.0, 3.5]",
                         'payload.events=[{t = 0.2, action = "release"}]', "duration=1.5"], ()),
        # released onto the table, grasped again where it lies, then the vehicle climbs 0.4 m:
        # the payload leaves the table top
        "lifted_off_box": (['payload.events=[{t = 0.2, action = "release"}, {t = 0.8, action = "grasp"}]',
                            'trajectory.vehicle.segments=[{t = 1.0, duration = 1.0, profile = "min_jerk", '
                            'end = [0.0, 0.0, 1.4]}]', "duration=2.6"],
                           [("table", (-0.3, -0.3, 0.0), (0.3, 0.3, 0.5))]),
    }[case]
    s = load_scenario(HOVER, QUIET + over)
    (ma, oa), (mb, ob) = _fly(s, tmp_path / "on", True, boxes), _fly(s, tmp_path / "off", False, boxes)
    assert ma["termination"] == mb["termination"] and ma["sim_time_s"] == mb["sim_time_s"]
    assert oa.seen == ob.seen and oa.seen >= 10  # the contacts happen, on the same samples
    assert oa.samples - oa.seen >= 10  # and there are ticks without one (where the gate can close)
    for st in STREAMS:
        a, b = read_stream_numpy(tmp_path / "on", st), read_stream_numpy(tmp_path / "off", st)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{case}: {st}.{k}")
    assert ma["termination"] == "completed" or case == "cannot_lift_off"
    arm = read_stream_numpy(tmp_path / "on", "arm")
    if case == "payload_on_box":
        assert 0.5 < arm["payload_pz"][-1] < 0.53  # resting on the table top (sphere radius 12 mm)
    if case == "fast_impact":
        truth_vz = np.diff(arm["payload_pz"]) / np.diff(arm["t"])
        assert truth_vz.min() < -7.5  # the impact is fast: more than 3 cm per two 2 ms steps
        assert arm["payload_pz"][-1] < 0.05  # on the floor
    if case == "lifted_off_box":
        assert arm["payload_pz"][-1] > 0.75  # lifted 0.25 m or more above the table top
        last = max(i for i, (seen, _) in enumerate(oa.trace) if seen)
        assert last < len(oa.trace) - 20  # the contact ends, 0.2 s or more before the end
        assert oa.trace[-1][1] - oa.trace[last][1] > 50  # and the gate skips passes after it
    assert ob.trace[-1][1] == 0  # gate off: no pass skipped


def test_gate_skips_the_collision_pass_in_hover(tmp_path):
    """Hover with the Delta: most ticks skip the pass, and the run is the same bit for bit."""
    s = load_scenario(HOVER, QUIET + ["duration=1"])
    (ma, oa), (mb, ob) = _fly(s, tmp_path / "on", True), _fly(s, tmp_path / "off", False)
    assert oa.seen == 0 and ob.seen == 0
    ticks = round(1.0 / float(s.physics.timestep))
    assert oa.trace[-1][1] > 0.9 * ticks  # skipped on nearly every tick
    assert ob.trace[-1][1] == 0
    for st in STREAMS:
        a, b = read_stream_numpy(tmp_path / "on", st), read_stream_numpy(tmp_path / "off", st)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"hover: {st}.{k}")


def test_gate_margin_grows_with_the_speed():
    """The gate's test on a set state: the released payload (arm none) 3 cm above the floor,
    the airframe far off. At rest, or at 3 m/s (2 dt v + 1 cm = 2.2 cm), no contact can happen
    in the next tick; falling at 10 m/s (2 dt v + 1 cm = 5 cm), it can."""
    s = load_scenario(HOVER, QUIET + ['arm="none"', 'payload.events=[{t = 0.0, action = "release"}]'])
    plant = build_plant(s)
    m, d, sim = plant.model, plant.data, plant.sim
    assert float(m.opt.timestep) == 0.002
    body = [b for b in range(m.nbody) if m.body(b).name == "payload"]
    assert len(body) == 1, [m.body(b).name for b in range(m.nbody)]
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body[0] and (m.geom_contype[g] or m.geom_conaffinity[g])]
    assert len(geoms) == 1 and m.geom_type[geoms[0]] == mujoco.mjtGeom.mjGEOM_SPHERE
    r = float(m.geom_rbound[geoms[0]]) + float(m.geom_margin[geoms[0]])
    qa, va = int(m.jnt_qposadr[m.body_jntadr[body[0]]]), int(m.jnt_dofadr[m.body_jntadr[body[0]]])
    free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE and m.jnt_bodyid[j] != body[0]]
    for j in free:  # every other free body (the airframe) 5 m up
        d.qpos[int(m.jnt_qposadr[j]) + 2] = 5.0
    d.qpos[qa:qa + 3] = [2.0, 2.0, r + 0.03]
    d.qpos[qa + 3:qa + 7] = [1.0, 0.0, 0.0, 0.0]
    got = {}
    for v in (0.0, 3.0, 10.0):
        d.qvel[:] = 0.0
        d.qvel[va + 2] = -v
        mujoco.mj_forward(m, d)
        got[v] = sim.contacts_possible()
    assert got == {0.0: False, 3.0: False, 10.0: True}
    off = build_plant(s, contact_gate=False)
    assert off.sim.contacts_possible()  # gate off: always the pass
