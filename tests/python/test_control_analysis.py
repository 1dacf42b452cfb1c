"""Linear analysis of the roll/pitch loop (docs/control.md quotes these figures)."""

import control as ct
import numpy as np
import pytest

from deltaquad import _core
from deltaquad.control import FlightControllerParams, analysis


@pytest.fixture(scope="module")
def params():
    return FlightControllerParams()


@pytest.mark.parametrize("axis", [0, 1])
def test_reference_model_is_stable(params, axis):
    ev = analysis.am_eigenvalues(params, axis)
    assert ev.shape == (6,)
    assert np.all(ev.real < -0.3)  # slowest: the attitude integrator, about -0.33 1/s
    # the dominant (rate/attitude) pair is reasonably damped
    pair = ev[np.abs(ev.imag) > 1e-6]
    zeta = -pair.real / np.abs(pair)
    assert np.all(zeta > 0.5)


def test_baseline_margins(params):
    m = analysis.margins(params, 0, l1=False)
    assert m.phase_margin_deg == pytest.approx(43.0, abs=1.0)
    assert m.gain_margin_db == pytest.approx(33.2, abs=1.0)
    assert m.w_gc == pytest.approx(14.9, abs=0.5)
    # continuous model from A_m (with the ZOH's half-sample delay) agrees with the sampled loop
    mc = analysis.margins_continuous(params, 0)
    assert mc.phase_margin_deg == pytest.approx(m.phase_margin_deg, abs=1.0)
    assert mc.gain_margin_db == pytest.approx(m.gain_margin_db, abs=1.0)


def test_continuous_margins_match_python_control(params):
    d = analysis._axis_design(params, 0)
    A, Bm = np.asarray(d.Am), np.asarray(d.Bm)
    k = params.quad.motor_tau * A[2, :]
    k[2] += 1
    L = ct.ss(A - np.outer(Bm, k), Bm[:, None], -k[None, :], 0) * ct.tf(*ct.pade(d.Ts / 2, 4))
    gm, pm, sm, wpc, wgc, wms = ct.stability_margins(L, returnall=True)
    up = min(g for g, w in zip(gm, wpc) if w > max(wgc))
    mc = analysis.margins_continuous(params, 0)
    assert mc.phase_margin_deg == pytest.approx(min(pm), abs=0.3)
    assert mc.gain_margin_db == pytest.approx(20 * np.log10(up), abs=0.3)


def test_l1_time_delay_margin(params):
    m = analysis.margins(params, 0, l1=True)
    tdm = m.delay_margin
    assert 0.020 < tdm < 0.028  # 23.9 ms at omega_c = 100 rad/s
    assert m.phase_margin_deg > 55
    # cross-check: closing the sampled loop through whole-sample delays
    loop = analysis.loop_discrete(params, 0, l1=True)
    n_ok = int(np.floor(tdm / loop.Ts))
    assert loop.closed_loop_radius(n_ok - 1) < 1
    assert loop.closed_loop_radius(n_ok + 1) > 1
    base = analysis.margins(params, 0, l1=False)
    assert base.delay_margin > tdm  # the price of the fast adaptive loop


def test_discrete_loop_model_matches_the_core_step_for_step(params):
    """The analysis' linear model of baseline + L1 reproduces the core FlightController."""
    p = params.native
    p.enable_position = p.enable_ctf = p.enable_ee_hold = False
    fc = _core.FlightController()
    assert fc.init(p) == _core.Status.ok
    loop = analysis.loop_discrete(params, 0, l1=True)
    x = np.zeros(loop.A.shape[0])
    x[0], x[1] = 0.02, -0.1  # the core primes its states from the first sample: match them
    x[6], x[7], x[11] = 0.02, -0.1, -0.1  # x_hat(0) = x(0)
    x[4] = -0.1              # derivative filter primed with the first rate
    sp = _core.Setpoints()
    sp.thrust = 10.8
    err = 0.0
    for k in range(400):
        up = 0.01 * np.sin(0.05 * k) + 0.004 * np.cos(0.31 * k)
        s = _core.Sensors()
        s.att = np.array([x[0], 0, 0])
        s.rate_B = np.array([x[1], 0, 0])
        u_core = fc.step(loop.Ts, s, sp).telemetry.torque_cmd_B[0]
        u_model = (loop.C @ x + loop.D[0, 0] * up).item()
        err = max(err, abs(u_core - u_model))
        x = loop.A @ x + loop.B[:, 0] * up
    assert err < 1e-9


def test_new_loop_keeps_the_delay_margin():
    """The controller past the thesis: preview, servo feedback and the reaction torque are
    feedforward; the payload estimate closes a slow loop (an integral action on the feedback
    torque in its linear, full-gain limit). With it and the L1 the delay margin stays >= 20 ms,
    checked by closing the sampled loop through 10 samples (20 ms) of delay."""
    from deltaquad.control import analysis

    m = analysis.margins(l1=True, payload=True)
    assert m.delay_margin >= 0.020
    assert m.phase_margin_deg > 45 and m.gain_margin_db > 20
    loop = analysis.loop_discrete(l1=True, payload=True)
    assert loop.closed_loop_radius(10) < 1.0
    ref = analysis.margins(l1=True)
    assert m.phase_margin_deg < ref.phase_margin_deg  # the extra integral action costs phase
