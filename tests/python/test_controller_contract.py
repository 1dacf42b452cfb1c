"""The controller contract: every controller implementation the plant can fly (the C++
FlightController port, its Python reference, the C interface over the host's float core
(``impl = "host_float"``), a Python plug-in controller) reads the
port's input by the field names the bindings export (dqp::kControllerInputFields) and
passes the same named-field checks: hover thrust, the sign of its answer to a position
error, a roll rate and a sagging pack, and (where it drives an arm) the servo goals."""

import numpy as np
import pytest

from deltaquad import _plant
from deltaquad.sim.controller import load_controller
from deltaquad.sim.mcu import HostFloatFlightController
from deltaquad.sim.plant import build_plant
from deltaquad.sim.port import INPUT_FIELDS, OUTPUT_FIELDS, field_views
from deltaquad.sim.scenario import load_scenario

from fc_port_reference import reference_for
from sim_helpers import HOVER


def test_the_layout_is_the_bindings_and_tiles_the_arrays():
    assert INPUT_FIELDS == dict(_plant.CONTROLLER_INPUT_FIELDS)
    for fields, size in ((INPUT_FIELDS, _plant.CONTROLLER_INPUT_SIZE), (OUTPUT_FIELDS, _plant.CONTROLLER_OUTPUT_SIZE)):
        nxt = 0
        for off, n in fields.values():
            assert off == nxt and n >= 1
            nxt += n
        assert nxt == size
    assert INPUT_FIELDS["quat_WB"][1] == 4 and INPUT_FIELDS["sp_yaw"][1] == 1
    assert OUTPUT_FIELDS == {"motor_cmd": (0, 4), "servo_goal": (4, 3)}


@pytest.fixture(scope="module")
def ctx():
    s = load_scenario(HOVER, ["duration=0.1", "controller.kind=ctf_l1"])
    return s, build_plant(s).context


IMPLEMENTATIONS = {
    "cpp_port": (lambda s, c: load_controller("ctf_l1", "", c, spec=s.controller).port(), True),
    "python_reference": (lambda s, c: reference_for(s.controller, c), True),
    "host_float": (lambda s, c: HostFloatFlightController(
        load_controller("ctf_l1", "", c, spec=s.controller).params, c), True),
    "python_plugin": (lambda s, c: load_controller("python", "hover_controller:factory", c), False),
}


def _hover_input(c, V=12.0):
    inp = np.zeros(_plant.CONTROLLER_INPUT_SIZE)
    f = field_views(inp)
    f["dt"][:] = c.control_dt
    f["pos_W"][:] = f["sp_pos_W"][:] = [0.0, 0.0, 1.0]
    f["quat_WB"][:] = [1.0, 0.0, 0.0, 0.0]
    f["sp_arm"][:] = [0.0, 0.0, -0.18]
    f["battery_V"][:] = V
    f["accel_B"][:] = [0.0, 0.0, c.gravity]  # the IMU at rest: specific force +g up
    return inp, f


def _step(ctrl, inp, n=1):
    out = np.zeros(_plant.CONTROLLER_OUTPUT_SIZE)
    for _ in range(n):
        ctrl.step(inp, out)
    return out, field_views(out, OUTPUT_FIELDS)


def _thrust(c, u, V):
    q = c.quad
    omega = np.asarray(u) * q.omega_max * V / c.v_nominal
    return q.k_F * omega**2


@pytest.mark.parametrize("name", list(IMPLEMENTATIONS))
def test_controller_contract(name, ctx):
    s, c = ctx
    make, drives_arm = IMPLEMENTATIONS[name]
    P = c.quad.rotor_positions()
    # hover: commands in (0, 1), the thrust carries the known mass
    ctrl = make(s, c)
    getattr(ctrl, "reset", lambda: None)()
    inp, f = _hover_input(c)
    _, o = _step(ctrl, inp)
    u0 = o["motor_cmd"].copy()
    assert np.all((u0 > 0.05) & (u0 < 0.95)), u0
    assert _thrust(c, u0, 12.0).sum() == pytest.approx(c.mass * c.gravity, rel=0.15)
    if drives_arm:  # the platform setpoint in D becomes joint goals (IK: all three equal on the axis)
        g = o["servo_goal"]
        assert np.all(np.isfinite(g)) and np.ptp(g) < 1e-9 and 0.1 < g[0] < 1.4
    # a sagging pack needs larger commands for the same speeds (u ~ 1/V)
    ctrl = make(s, c)
    getattr(ctrl, "reset", lambda: None)()
    inp, f = _hover_input(c, V=10.0)
    _, o = _step(ctrl, inp)
    assert o["motor_cmd"].mean() == pytest.approx(u0.mean() * 12.0 / 10.0, rel=0.02)
    # the setpoint 0.5 m ahead (+x): pitch toward +x, i.e. a positive torque about +y_B,
    # tau_y = -sum x_i T_i: the rear rotors push harder
    for axis, sign in ((0, 1.0), (1, -1.0)):
        ctrl = make(s, c)
        getattr(ctrl, "reset", lambda: None)()
        inp, f = _hover_input(c)
        f["sp_pos_W"][axis] += 0.5
        _, o = _step(ctrl, inp, n=3)
        T = _thrust(c, o["motor_cmd"], 12.0)
        tau = -np.dot(P[:, 0], T) if axis == 0 else np.dot(P[:, 1], T)  # about +y_B, about +x_B
        # to move +y the body rolls negative about +x (thrust tilts toward +y)
        assert sign * tau > 1e-4, (name, axis, tau)
    # a roll rate (+x_B) is damped: a negative torque about +x_B, tau_x = sum y_i T_i
    ctrl = make(s, c)
    getattr(ctrl, "reset", lambda: None)()
    inp, f = _hover_input(c)
    f["omega_B"][:] = f["gyro_B"][:] = [1.0, 0.0, 0.0]
    _, o = _step(ctrl, inp)
    assert np.dot(P[:, 1], _thrust(c, o["motor_cmd"], 12.0)) < -1e-4
