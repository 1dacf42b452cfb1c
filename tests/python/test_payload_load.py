"""The payload estimate from the servos' present load through the package: the static load
model against the dynamics and a finite difference, the estimator on quantised readings,
the present-load register's resolution."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import deltaquad as dq
from deltaquad import _core
from deltaquad.control.params import ArmFeedforwardParams
from deltaquad.sim.servo import ServoParams

G = np.array([0.0, 0.0, -9.81])


def _poses(g):
    pts = np.array([[0.0, 0.0, -0.18], [0.03, -0.02, -0.21], [-0.04, 0.05, -0.16]])
    return pts, dq.delta.inverse_kinematics(g, pts)


def test_static_load_is_the_dynamics_at_rest_linear_in_the_payload():
    g = dq.DeltaGeometry()
    pts, th = _poses(g)
    grav = np.array([0.6, -0.4, -9.75])
    tau_arm, s = dq.delta.static_load(g, dq.DeltaInertia(), th, gravity_D=grav)
    z = np.zeros_like(pts)
    for m in (0.0, 0.05, 0.15):
        for off in ((0.0, 0.0, 0.0), (0.02, -0.01, -0.05)):
            mi = dataclasses.replace(dq.DeltaInertia(), payload_mass=m, payload_offset=off)
            tau = dq.delta.actuator_torques(g, mi, pts, z, z, gravity_D=grav)
            np.testing.assert_allclose(tau_arm + m * s, tau, atol=1e-12)
    # s = -g . dp/dtheta_i (virtual work of the payload's weight), by central differences of the FK
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        dp = (dq.delta.forward_kinematics(g, th + e, check_limits=False)
              - dq.delta.forward_kinematics(g, th - e, check_limits=False)) / (2 * h)
        np.testing.assert_allclose(s[:, i], -(dp @ grav), rtol=1e-7, atol=1e-9)
    with pytest.raises(ValueError, match="gravity_D"):
        dq.delta.static_load(g, dq.DeltaInertia(), th, gravity_D=[0.0, np.nan, -9.81])


def _register(tau, rng, sp: ServoParams):
    """The present-load register (dqp::servo_load_reading): noise, 10-bit magnitude, sign."""
    lsb = sp.load_full_scale / 1023
    x = tau + sp.load_noise * rng.standard_normal(tau.shape)
    return np.sign(x) * np.minimum(1023, np.rint(np.abs(x) / lsb)) * lsb


def test_estimator_on_register_readings_is_within_the_resolution():
    """Readings of the dynamics' static torques with a 50 g payload, quantised with one step of
    noise, at the servo bus rate: the estimate is within the register's resolution mapped to
    mass, |s|_1 lsb / 2 / |s|^2 (a bias of half a step on every joint), a few grams."""
    g = dq.DeltaGeometry()
    sp = ServoParams()
    p = ArmFeedforwardParams().native
    lsb = sp.load_full_scale / 1023
    rng = np.random.default_rng(11)
    pts, th = _poses(g)
    for k in range(len(pts)):
        tau_arm, s = dq.delta.static_load(g, dq.DeltaInertia(), th[k])
        tol = np.abs(s).sum() * lsb / 2 / (s @ s)
        assert tol < 0.005
        mi = dataclasses.replace(dq.DeltaInertia(), payload_mass=0.05)
        tau = dq.delta.actuator_torques(g, mi, pts[k], np.zeros(3), np.zeros(3))
        n = 300
        readings = _register(np.tile(tau, (n, 1)), rng, sp)
        est = _core.payload_load_run(p, readings, np.tile(tau_arm, (n, 1)), np.tile(s, (n, 1)),
                                     np.ones(n, bool), 1 / sp.bus_rate_hz)
        assert abs(est[-1] - 0.05) < tol, (pts[k], est[-1], tol)
        assert np.all((est >= 0) & (est <= p.payload_max))
        # readings while the arm moves are not taken
        slow = np.r_[np.ones(100, bool), np.zeros(n - 100, bool)]
        est2 = _core.payload_load_run(p, np.vstack([readings[:100], np.full((n - 100, 3), 3.0)]),
                                      np.tile(tau_arm, (n, 1)), np.tile(s, (n, 1)), slow, 1 / sp.bus_rate_hz)
        assert est2[-1] == est2[99]


def test_register_parameters_are_checked():
    with pytest.raises(ValueError, match="load_full_scale"):
        ServoParams(load_full_scale=0.0)
    with pytest.raises(ValueError, match="load_noise"):
        ServoParams(load_noise=-1e-3)
    n = ServoParams().native()
    assert n.load_full_scale == pytest.approx(2.6) and n.load_noise == pytest.approx(2.6 / 1023)


def _fly_recording_loads(overrides, duration=0.4):
    """Hover with the C++ port in the loop; the present loads the controller was handed each
    control step, and the plant's servo log (torque the servos delivered)."""
    from deltaquad import scenarios
    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.port import INPUT_FIELDS
    from deltaquad.sim.scenario import load_scenario

    s = load_scenario(scenarios.find("hover"), [f"duration={duration}", "controller.kind=ctf_l1",
                                                "trajectory.settle=0.0", *overrides])
    plant = build_plant(s)
    port = load_controller(s.controller.kind, s.controller.entry, plant.context, spec=s.controller).port()
    o, n = INPUT_FIELDS["arm_load"]
    rows = []

    class Recorder:
        def reset(self):
            port.reset()

        def step(self, inp, out):
            port.step(inp, out)
            rows.append(np.array(inp[o:o + n]))

    attach(plant.sim, Recorder())
    k = int(round(duration / plant.model.opt.timestep))
    plant.sim.reserve_logs(k)
    plant.sim.reset(plant.hover_omega)
    assert plant.sim.run(k) == 0
    return np.array(rows), s


def test_the_plant_reports_the_servo_torque_as_the_register_does():
    lsb = ServoParams().load_full_scale / 1023
    off, _ = _fly_recording_loads([])
    assert np.isnan(off).all()  # not read unless asked (the thesis' runs)
    a, s = _fly_recording_loads(["servo.read_load=true", "seed=3"])
    b, _ = _fly_recording_loads(["servo.read_load=true", "seed=3"])
    c, _ = _fly_recording_loads(["servo.read_load=true", "seed=4"])
    assert np.isfinite(a).all()
    np.testing.assert_allclose(a / lsb, np.rint(a / lsb), atol=1e-9)  # whole register steps
    np.testing.assert_array_equal(a, b)                                # seeded
    assert np.any(a != c)
    # held between the bus readings: one new value per bus period at most (5 control steps)
    changes = np.count_nonzero(np.any(np.diff(a, axis=0) != 0, axis=1))
    assert changes <= len(a) // 5 + 1
    # the arm holds itself (and the 25 g payload): the mean reading is the static load's sign
    # and size, within a few register steps of the model at the rest pose
    g = dq.DeltaGeometry()
    th = dq.delta.inverse_kinematics(g, [0.0, 0.0, -0.18])
    mi = dataclasses.replace(dq.DeltaInertia(), payload_mass=s.payload.mass)
    tau = dq.delta.actuator_torques(g, mi, [0.0, 0.0, -0.18], np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(a[len(a) // 2:].mean(axis=0), tau, atol=6 * lsb)
