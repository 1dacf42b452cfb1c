"""The plant's contact gate (SimConfig.contact_gate, plant/src/sim.cpp): MuJoCo's collision
pass is skipped on ticks where no two collision geoms can touch. Runs with contacts (a
payload dropped on the floor and on an obstacle box, an airframe that cannot lift off)
are the same bit for bit with the gate on and off, and the contacts happen."""

from pathlib import Path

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
    """Observer: how many of its samples (every 10 ms) see a contact."""
    every_s = 0.01

    def __init__(self):
        self.seen = self.samples = 0

    def __call__(self, plant):
        self.samples += 1
        self.seen += plant.data.ncon > 0


def _fly(s, out, gate, boxes=()):
    model = build_model(s, boxes=boxes) if boxes else None
    plant = build_plant(s, model, contact_gate=gate)
    obs = Contacts()
    m = _run(s, plant, load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller),
             out, False, False, obs, (), None)
    return m, obs


@pytest.mark.parametrize("case", ["payload_on_floor", "payload_on_box", "cannot_lift_off"])
def test_gate_changes_nothing_where_contacts_happen(tmp_path, case):
    over, boxes = {
        "payload_on_floor": (['arm="none"', 'payload.events=[{t = 0.2, action = "release"}]', "duration=2"], ()),
        # the Delta's payload released over a table 0.5 m high: sphere on box, not the floor
        "payload_on_box": (['payload.events=[{t = 0.2, action = "release"}]', "duration=1.5"],
                           [("table", (-0.3, -0.3, 0.0), (0.3, 0.3, 0.5))]),
        # rotors too weak to lift: the airframe and its arm sit on the floor (overloaded)
        "cannot_lift_off": (["duration=2", "vehicle.omega_max=500", "vehicle.omega_min=50"], ()),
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
    if case == "payload_on_box":
        arm = read_stream_numpy(tmp_path / "on", "arm")
        assert 0.5 < arm["payload_pz"][-1] < 0.53  # resting on the table top (sphere radius 12 mm)
