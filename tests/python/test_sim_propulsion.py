"""Propulsion model against its own physics: first-order rotor lag (time constant),
voltage-limited speed, thrust and torque scaled with air density, motor current,
body drag."""

import math

import numpy as np
import pytest

import deltaquad as dq
from deltaquad import _plant
from deltaquad.sim.propulsion import PropulsionParams


def native():
    return PropulsionParams().native(dq.QuadParams())


def test_motor_step_response_time_constant_within_2_percent():
    p = native()
    dt = 1e-3
    n = 400
    u = np.full((n, 4), 0.8)
    v = np.full(n, p.v_nominal)
    w0 = 0.3 * p.omega_max
    omega, _, _ = _plant.propulsion_run(p, u, v, 1.225, dt, w0)
    w_ss = 0.8 * p.omega_max
    t = dt * np.arange(1, n + 1)
    # fit ln((w_ss - w) / (w_ss - w0)) = -t / tau over the first three time constants
    sel = t < 3 * p.motor_tau
    y = np.log((w_ss - omega[sel, 0]) / (w_ss - w0))
    tau_fit = -1.0 / np.polyfit(t[sel], y, 1)[0]
    assert abs(tau_fit / p.motor_tau - 1) < 0.02
    # and the 63.2 % crossing, to the step
    k = np.argmax(omega[:, 0] >= w0 + (1 - math.exp(-1)) * (w_ss - w0))
    assert abs(t[k] - p.motor_tau) <= dt


def test_max_speed_scales_with_battery_voltage():
    p = native()
    n = 2000
    for volts in (12.6, 11.1, 9.9):
        omega, _, _ = _plant.propulsion_run(p, np.ones((n, 4)), np.full(n, volts), 1.225, 1e-3, 0.0)
        assert omega[-1, 0] == pytest.approx(p.omega_max * volts / p.v_nominal, rel=1e-6)
    omega, _, _ = _plant.propulsion_run(p, np.zeros((n, 4)), np.full(n, 11.1), 1.225, 1e-3, 500.0)
    assert omega[-1, 0] == pytest.approx(p.omega_min, rel=1e-6)  # idle when armed


def test_thrust_torque_and_current_follow_k_omega_squared_and_density():
    p = native()
    n = 3000
    u = np.tile([0.5, 0.6, 0.7, 0.8], (n, 1))
    for rho in (1.225, 1.0):
        omega, thrust, current = _plant.propulsion_run(p, u, np.full(n, 11.1), rho, 1e-3, 0.0)
        w = omega[-1]
        np.testing.assert_allclose(thrust[-1], p.k_F * rho / p.rho_ref * w**2, rtol=1e-12)
        expect_i = np.sum(p.k_Q * rho / p.rho_ref * w**3) / (p.efficiency * 11.1)
        assert current[-1] == pytest.approx(expect_i, rel=1e-12)


def test_body_drag_quadratic_and_opposing():
    p = native()
    f = np.array(_plant.body_drag(p, [2.0, 0.0, 0.0], 1.2))
    assert f[0] == pytest.approx(-0.5 * 1.2 * p.drag_area[0] * 4.0)
    f2 = np.array(_plant.body_drag(p, [4.0, 0.0, 0.0], 1.2))
    assert f2[0] == pytest.approx(4 * f[0])
    f3 = np.array(_plant.body_drag(p, [1.0, -1.0, 2.0], 1.2))
    assert np.dot(f3, [1.0, -1.0, 2.0]) < 0


def test_propulsion_params_validated():
    with pytest.raises(ValueError, match="PropulsionParams.efficiency"):
        PropulsionParams(efficiency=1.5)
    with pytest.raises(ValueError, match="drag_area"):
        PropulsionParams(drag_area=(0.1, -0.1, 0.1))
