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
    control step, the scenario, and the torques the servos delivered (the plant's servo log,
    one row per physics step)."""
    from deltaquad import scenarios
    from deltaquad.sim.controller import attach, load_controller
    from deltaquad.sim.plant import build_plant
    from deltaquad.sim.port import INPUT_FIELDS, STREAMS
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
    i = STREAMS.index("servo")
    cols, log = list(plant.sim.columns(i)), plant.sim.take(i)
    return np.array(rows), s, log[:, [cols.index(f"torque{j}") for j in range(3)]]


def test_the_plant_reports_the_servo_torque_as_the_register_does():
    lsb = ServoParams().load_full_scale / 1023
    off, _, _ = _fly_recording_loads([])
    assert np.isnan(off).all()  # not read unless asked (the thesis' runs)
    a, s, tau_true = _fly_recording_loads(["servo.read_load=true", "seed=3"])
    b, _, _ = _fly_recording_loads(["servo.read_load=true", "seed=3"])
    c, _, _ = _fly_recording_loads(["servo.read_load=true", "seed=4"])
    assert np.isfinite(a).all()
    np.testing.assert_allclose(a / lsb, np.rint(a / lsb), atol=1e-9)  # whole register steps
    np.testing.assert_array_equal(a, b)                                # seeded
    assert np.any(a != c)
    # held between the bus readings: one new value per bus period at most (5 control steps)
    changes = np.count_nonzero(np.any(np.diff(a, axis=0) != 0, axis=1))
    assert changes <= len(a) // 5 + 1
    # each reading is the register of the torque its servo delivered: the physics step j - 2
    # for the control step j = 1 (mod 5) that first sees it (read at the bus tick j - 1 from
    # the last step's torque, delivered feedback_latency = one 2 ms step later). Its error is
    # the noise (std 1 lsb, ServoParams.load_noise) and the rounding (uniform, lsb^2 / 12),
    # which that noise dithers, so: mean 0, std sqrt(1 + 1/12) lsb = 1.04 lsb.
    assert s.physics.timestep == 0.002 and s.rates.control_hz == 500.0 and ServoParams().bus_rate_hz == 100.0
    j = np.arange(2, len(a))
    j = j[j % 5 == 1]
    e = (a[j] - tau_true[j - 2]) / lsb
    n = e.size  # 117 readings (39 bus ticks, 3 servos)
    assert abs(e.mean()) < 4 * 1.04 / np.sqrt(n)  # 4 sigma of the mean: 0.39 lsb (seed 3: -0.05)
    assert 0.8 < e.std() < 1.3   # sqrt(1 + 1/12) = 1.04 (seed 3: 1.02); chi-square of 117 values: +-0.14 at 2 sigma
    assert np.abs(e).max() < 0.5 + 4.5  # half a step and 4.5 sigma of the noise (p = 8e-4 over the 117)
    # the arm holds itself (and the 25 g payload): the delivered torque's mean over the last
    # 0.2 s is the static model at the rest pose: over seeds 1-10, 0.18 lsb off on average,
    # 0.25 lsb std and at most 0.63 lsb (the vehicle's small hover motion), so 1.2 lsb is
    # that mean + 4 std
    g = dq.DeltaGeometry()
    mi = dataclasses.replace(dq.DeltaInertia(), payload_mass=s.payload.mass)
    tau = dq.delta.actuator_torques(g, mi, [0.0, 0.0, -0.18], np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(tau_true[len(tau_true) // 2:].mean(axis=0), tau, rtol=0, atol=1.2 * lsb)
    # the readings' mean over the same 0.2 s (20 bus ticks) samples the compliance control's
    # chatter, about 17 lsb std from one bus tick to the next: over seeds 1-30 it is 2.9 lsb
    # (std, the three joints pooled) from the static model, at most 8.6 lsb (2 of the 90 joint
    # means beyond 6 lsb); seed 3's worst joint is 4.2 lsb, inside the 6 lsb (2.1 std) asserted
    np.testing.assert_allclose(a[len(a) // 2:].mean(axis=0), tau, rtol=0, atol=6 * lsb)
