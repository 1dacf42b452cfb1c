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
