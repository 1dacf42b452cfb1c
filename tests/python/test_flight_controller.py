import math

import numpy as np
import pytest

from deltaquad import _core
from deltaquad.control import FlightController, FlightControllerParams, flag_names
from deltaquad.control import analysis  # noqa: F401  (the package imports cleanly)


def _level(fc, n=10, **sp):
    out = None
    for _ in range(n):
        out = fc.step(0.002, {"att": [0, 0, 0], "rate_B": [0, 0, 0], "pos_W": [0, 0, 1], "vel_W": [0, 0, 0]},
                      {"pos_W": [0, 0, 1], **sp})
    return out


def test_hover_commands_hover_speeds_and_rates():
    p = FlightControllerParams()
    fc = FlightController(p)
    omega, theta, tm = _level(fc, 5, theta=[0.6, 0.6, 0.6])
    hover = math.sqrt(p.position.mass * p.position.gravity / (4 * p.quad.k_F))
    np.testing.assert_allclose(omega, hover, rtol=1e-3)
    np.testing.assert_allclose(theta, 0.6)
    assert "ctf_external" not in flag_names(tm.flags)  # the built-in full Delta model
    # the arm at rest, centred: CTF torque ~0 about x, y
    assert np.abs(np.asarray(tm.torque_ff_B)[:2]).max() < 1e-3
    # multi-rate: the position loop ticks every 5th call at 500/100 Hz
    ticks = [fc.step(0.002, {}, {"pos_W": [0, 0, 1]})[2].pos_tick for _ in range(20)]
    assert sum(ticks) == 4


def test_position_error_tilts_the_right_way():
    fc = FlightController()
    _, _, tm = _level(fc, 1)
    out = fc.step(0.002, {"att": [0, 0, 0], "rate_B": [0, 0, 0], "pos_W": [0, 0, 1], "vel_W": [0, 0, 0]},
                  {"pos_W": [1.0, 0, 1]})
    for _ in range(5):
        out = fc.step(0.002, {}, {"pos_W": [1.0, 0, 1]})
    att = np.asarray(out[2].att_cmd)
    assert att[1] > 0.05  # +x target: pitch nose down is +pitch about y (x forward, z up)
    assert abs(att[0]) < 1e-9


def test_parts_are_logged_separately():
    fc = FlightController()
    _, _, tm = _level(fc, 3)
    out = fc.step(0.002, {"att": [0.05, 0, 0], "rate_B": [0.2, 0, 0]}, {"pos_W": [0, 0, 1]})
    tm = out[2]
    a = tm.attitude.angle[0]
    r = tm.attitude.rate[0]
    assert a.out == pytest.approx(a.p + a.i + a.d + a.ff)
    assert r.out == pytest.approx(r.p + r.i + r.d + r.ff)
    assert a.d < 0  # D on the measured (positive) rate
    total = np.asarray(tm.torque_baseline_B) + np.asarray(tm.torque_l1_B) + np.asarray(tm.torque_ff_B)
    np.testing.assert_allclose(tm.torque_cmd_B, total, atol=1e-12)
    l1 = tm.l1[0]
    lim = FlightControllerParams().l1.u_limit
    assert l1.u_a == pytest.approx(np.clip(l1.u_matched + l1.u_unmatched, -lim, lim))
    # a 0.05 rad attitude jump in one sample is a huge phi-channel (unmatched)
    # disturbance: its matched equivalent saturates u_a, and that is flagged
    assert l1.limited and "l1_limited" in flag_names(tm.flags)


def test_nan_inputs_fall_back_and_flag():
    fc = FlightController()
    _level(fc, 5)
    for k in range(80):
        omega, theta, tm = fc.step(0.002, {"att": [np.nan, 0, 0], "rate_B": [0, np.inf, 0]},
                                   {"pos_W": [np.nan, 0, 1], "theta": [np.nan, 0, 0]})
        assert np.all(np.isfinite(omega)) and np.all(np.isfinite(theta))
    names = flag_names(tm.flags)
    assert {"sensor_hold", "setpoint_hold", "failsafe"} <= set(names)


def test_end_effector_hold_through_the_controller():
    p = FlightControllerParams(enable_ee_hold=True)
    fc = FlightController(p)
    rpy = np.array([0.1, -0.05, 1.2])
    pos = np.array([0.5, 0.2, 1.0])
    R = np.asarray(_core.rotation_from_euler(rpy))
    target = pos + R @ (np.asarray(p.quad.delta_mount_B) + np.array([0.04, 0.0, -0.18]))
    _, theta, tm = fc.step(0.002, {"att": rpy, "pos_W": pos}, {"ee_target_W": target})
    assert not tm.ee.held
    import deltaquad as dq
    pD = dq.delta.forward_kinematics(p.ee_geom, theta)
    np.testing.assert_allclose(pos + R @ (np.asarray(p.quad.delta_mount_B) + pD), target, atol=1e-9)
    # an unreachable target holds the last command and flags it
    for _ in range(5):
        _, theta2, tm = fc.step(0.002, {"att": rpy, "pos_W": pos}, {"ee_target_W": pos + [0, 0, -3.0]})
    assert tm.ee.held and "ee_held" in flag_names(tm.flags)
    np.testing.assert_allclose(theta2, theta)


def test_unknown_fields_rejected():
    fc = FlightController()
    with pytest.raises(TypeError, match="unknown sensor field"):
        fc.step(0.002, {"gyro": [0, 0, 0]}, {})


def test_ctf_feeds_forward_the_arm_weight_moment():
    """Platform 80 mm to +y (the thesis' scenario start): the full model's weight moment about -x is
    cancelled by a +x feedforward, and the thesis variant (actuator torques only) gives a different figure."""
    import deltaquad as dq
    p = FlightControllerParams()
    th = dq.delta.inverse_kinematics(p.ctf.geom, [0.0, 0.08, -0.18])
    ff = {}
    for model in ("full", "thesis"):
        import dataclasses
        fc = FlightController(dataclasses.replace(p, ctf=dataclasses.replace(p.ctf, model=model)))
        for _ in range(600):  # servo model settles at the command
            _, _, tm = fc.step(0.002, {"att": [0, 0, 0], "rate_B": [0, 0, 0], "pos_W": [0, 0, 1]},
                               {"pos_W": [0, 0, 1], "theta": th})
        ff[model] = np.asarray(tm.torque_ff_B)
    m_arm = p.ctf.inertia.platform_mass
    assert ff["full"][0] > m_arm * 9.8 * 0.08
    assert abs(ff["full"][0] - ff["thesis"][0]) > 1e-3
