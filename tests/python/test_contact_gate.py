"""The plant's contact gate (SimConfig.contact_gate, plant/src/sim.cpp): MuJoCo's collision
pass is skipped on ticks where no two collision geoms can touch. Runs with contacts (a
payload dropped on the floor and on an obstacle box, an airframe that cannot lift off)
are the same bit for bit with the gate on and off, and the contacts happen; so are fast
impacts (drops from 8 m, 12.5 m/s: 2.5 cm a step, past the 2 cm of fixed travel of the two
geoms) and a payload lifted off a table (a contact that ends, then skipped collision passes). The gate
skips the pass in hover, and its test grows with the speed (Sim.contacts_possible)."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from deltaquad.sim.controller import load_controller
from deltaquad.sim.logio import read_stream_numpy
from deltaquad.sim.mjcf import airframe_spec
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


@pytest.mark.parametrize("case", ["payload_on_floor", "payload_on_box", "cannot_lift_off", "lifted_off_box"])
def test_gate_changes_nothing_where_contacts_happen(tmp_path, case):
    over, boxes = {
        "payload_on_floor": (['arm="none"', 'payload.events=[{t = 0.2, action = "release"}]', "duration=2"], ()),
        # the Delta's payload released over a table 0.5 m high: sphere on box, not the floor
        "payload_on_box": (['payload.events=[{t = 0.2, action = "release"}]', "duration=1.5"],
                           [("table", (-0.3, -0.3, 0.0), (0.3, 0.3, 0.5))]),
        # rotors too weak to lift: the airframe and its arm sit on the floor (overloaded)
        "cannot_lift_off": (["duration=2", "vehicle.omega_max=500", "vehicle.omega_min=50"], ()),
        # released onto the table, grasped again where it lies, then the vehicle climbs 0.4 m:
        # the payload leaves the table top
        "lifted_off_box": (['payload.events=[{t = 0.2, action = "release"}, {t = 0.8, action = "grasp"}]',
                            'trajectory.vehicle.segments=[{t = 1.0, duration = 1.0, profile = "min_jerk", '
                            'position = [0.0, 0.0, 1.4]}]', "duration=2.6"],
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


def test_gate_changes_nothing_in_fast_impacts(tmp_path):
    """The payload dropped from 8 m (arm none) hits the floor at 12.5 m/s, 2.5 cm a step: more
    than the gate's fixed travel (1 cm for each of the two geoms), so only its speed term keeps
    the contact. Eight drop heights 4 mm apart put the last tick before the impact at every
    phase of a step; each run is the same bit for bit with the gate on and off."""
    for i in range(8):
        h = 8.0 + 0.004 * i
        s = load_scenario(HOVER, QUIET + ['arm="none"', f"trajectory.vehicle.position=[0.0, 0.0, {h}]",
                                          'payload.events=[{t = 0.2, action = "release"}]', "duration=2.0"])
        on, off = tmp_path / f"on{i}", tmp_path / f"off{i}"
        (ma, oa), (mb, ob) = _fly(s, on, True), _fly(s, off, False)
        assert ma["termination"] == mb["termination"] == "completed"
        assert oa.seen == ob.seen >= 10 and oa.trace[-1][1] > 0
        a, b = read_stream_numpy(on, "arm"), read_stream_numpy(off, "arm")
        assert (np.diff(a["payload_pz"]) / np.diff(a["t"])).min() < -12.0  # > 2.4 cm per 2 ms step
        assert a["payload_pz"][-1] < 0.05  # on the floor
        for st in STREAMS:
            a, b = read_stream_numpy(on, st), read_stream_numpy(off, st)
            for k in a:
                np.testing.assert_array_equal(a[k], b[k], err_msg=f"drop from {h} m: {st}.{k}")


def _payload_plant(s, edit=None, model_edit=None, gate=True):
    """The airframe-only model (arm none) with its payload as a free body, ``edit(spec)``
    applied before it compiles and ``model_edit(model)`` after."""
    spec = airframe_spec(s.vehicle, timestep=s.physics.timestep, integrator=s.physics.integrator,
                         position=s.initial.position, yaw=s.initial.yaw, payload_mass=s.payload.mass)
    if edit is not None:
        edit(spec)
    model = spec.compile()
    if model_edit is not None:
        model_edit(model)
    return build_plant(s, model, contact_gate=gate)


def _gate_above_floor(plant, v, gap=0.04):
    """contacts_possible with the payload ``gap`` above the floor (beyond both margins),
    falling at ``v``, and every other free body (the airframe) 5 m up."""
    m, d, sim = plant.model, plant.data, plant.sim
    body = m.body("payload").id
    geom = m.geom("payload").id
    floor = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE and m.geom_bodyid[g] == 0]
    assert m.geom_type[geom] == mujoco.mjtGeom.mjGEOM_SPHERE and len(floor) == 1
    r = float(m.geom_rbound[geom]) + float(m.geom_margin[geom]) + float(m.geom_margin[floor[0]])
    qa, va = int(m.jnt_qposadr[m.body_jntadr[body]]), int(m.jnt_dofadr[m.body_jntadr[body]])
    for j in range(m.njnt):
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE and m.jnt_bodyid[j] != body:
            d.qpos[int(m.jnt_qposadr[j]) + 2] = 5.0
    d.qpos[qa:qa + 3] = [2.0, 2.0, r + gap]
    d.qpos[qa + 3:qa + 7] = [1.0, 0.0, 0.0, 0.0]
    d.qvel[:] = 0.0
    d.qvel[va + 2] = -v
    mujoco.mj_forward(m, d)
    return sim.contacts_possible()


PAYLOAD_FREE = QUIET + ['arm="none"', 'payload.events=[{t = 0.0, action = "release"}]']


def test_gate_margin_grows_with_the_speed():
    """The gate's test on a set state: the payload 4 cm above the floor. Each of the two geoms
    gets 1 cm of fixed travel, the payload 2 dt v more: at rest (2 cm) or at 3 m/s (3.2 cm)
    no contact can happen in the next tick; falling at 10 m/s (6 cm), it can."""
    s = load_scenario(HOVER, PAYLOAD_FREE)
    plant = build_plant(s)
    assert float(plant.model.opt.timestep) == 0.002
    assert {v: _gate_above_floor(plant, v) for v in (0.0, 3.0, 10.0)} == {0.0: False, 3.0: False, 10.0: True}
    assert _gate_above_floor(build_plant(s, contact_gate=False), 0.0)  # gate off: always the pass


def test_gate_honours_explicit_pairs_overrides_and_moving_planes():
    """At rest 4 cm above the floor the gate is closed (above); it opens for an explicit
    payload-floor pair of 10 cm margin, an explicit pair within the payload's body, the
    override of the contact parameters (o_margin 10 cm), a plane on a moving (mocap) body and
    a sphere on a mocap body far from everything (mocap_pos can move it between ticks)."""
    s = load_scenario(HOVER, PAYLOAD_FREE)
    assert not _gate_above_floor(_payload_plant(s), 0.0)
    floor = "floor"

    def floor_pair(spec):
        assert spec.geom(floor) is not None
        spec.add_pair(geomname1="payload", geomname2=floor, margin=0.1)

    def body_pair(spec):
        spec.body("payload").add_geom(name="shell", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0],
                                      density=0.0, contype=0, conaffinity=0)
        spec.add_pair(geomname1="payload", geomname2="shell")

    def moving_plane(spec):  # a mocap body's plane (MuJoCo allows planes on static bodies only), 1 m down
        deck = spec.worldbody.add_body(name="deck", pos=[0.0, 0.0, -1.0], mocap=True)
        deck.add_geom(name="deck", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.1, 0.1, 0.01], contype=1, conaffinity=1)

    def mocap_sphere(spec):  # 1 m away from everything: only its being a mocap body's opens the gate
        puck = spec.worldbody.add_body(name="puck", pos=[3.0, 0.0, 1.0], mocap=True)
        puck.add_geom(name="puck", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0], contype=1, conaffinity=1)

    def override(model):
        model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_OVERRIDE
        model.opt.o_margin = 0.1

    got = {"floor_pair": _gate_above_floor(_payload_plant(s, floor_pair), 0.0),
           "body_pair": _gate_above_floor(_payload_plant(s, body_pair), 0.0),
           "moving_plane": _gate_above_floor(_payload_plant(s, moving_plane), 0.0),
           "mocap_sphere": _gate_above_floor(_payload_plant(s, mocap_sphere), 0.0),
           "override": _gate_above_floor(_payload_plant(s, model_edit=override), 0.0)}
    assert got == dict.fromkeys(got, True)


def test_gate_restores_the_models_own_flags(tmp_path):
    """Contacts switched off in the model mid-run (by the user) stay off through gated ticks."""
    s = load_scenario(HOVER, QUIET + ["duration=0.3"])
    plant = build_plant(s)
    off = int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    seen = []

    class SwitchOff:
        every_s = 0.01

        def __call__(self, p):
            seen.append((p.sim.state()["contact_gated_ticks"], bool(p.model.opt.disableflags & off)))
            if len(seen) == 10:
                p.model.opt.disableflags |= off

    _run(s, plant, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller),
         tmp_path, False, False, SwitchOff(), (), None)
    assert seen[-1][0] > seen[10][0] > 0  # the gate skips passes before and after the switch
    assert [f for _, f in seen[11:]] == [True] * (len(seen) - 11)


def test_gate_follows_the_model_as_edited():
    """The gate's tables come from the model as it is at each run() (and at each call of
    contacts_possible): a payload margin set after the plant is built, beyond the payload's
    4 cm gap to the floor, opens the gate; set back, it closes again."""
    s = load_scenario(HOVER, PAYLOAD_FREE)
    plant = build_plant(s)
    assert not _gate_above_floor(plant, 0.0)
    g = plant.model.geom("payload").id
    plant.model.geom_margin[g] = 0.1
    assert plant.sim.contacts_possible()
    plant.model.geom_margin[g] = 0.0
    assert not plant.sim.contacts_possible()


def test_gate_follows_the_model_edited_mid_run(tmp_path):
    """Hover with the Delta, the gate skipping nearly every tick; after 0.1 s the floor's margin
    becomes 5 m (the vehicle within it): from the next chunk on no tick is skipped."""
    s = load_scenario(HOVER, QUIET + ["duration=0.3"])
    plant = build_plant(s)
    floor = plant.model.geom("floor").id
    seen = []

    class Widen:
        every_s = 0.01

        def __call__(self, p):
            seen.append(p.sim.state()["contact_gated_ticks"])
            if len(seen) == 10:
                p.model.geom_margin[floor] = 5.0

    _run(s, plant, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller),
         tmp_path, False, False, Widen(), (), None)
    assert seen[9] == 9 * 5  # until the widening: skipped on every tick (5 ticks per 10 ms, far from everything)
    assert seen[10:] == [seen[9]] * (len(seen) - 10)  # after: none skipped
