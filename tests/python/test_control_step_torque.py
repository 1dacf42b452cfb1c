"""At hover, a step of unknown body torque equal to a 25 g payload
at 80 mm reach, 0.025 kg * 9.81 m/s^2 * 0.08 m = 19.6 mN m about body x
(roll in our frame: a +y payload offset; the thesis calls the same move pitch
in its own frame). Baseline vs baseline + L1 on the rigid-body test plant
(tests/python/reference_plant.py; the same experiment in MuJoCo is
tests/python/test_sim_l1_step.py). The baseline's integrators remove the offset in steady
state, so the transient is judged: peak |roll| and the time after the step
from which |roll| stays within 10 % of its own peak.
"""

import numpy as np
import pytest

from deltaquad.control import FlightControllerParams
from reference_plant import peak_and_recovery, step_torque_response

TORQUE = 0.025 * 9.81 * 0.08


@pytest.fixture(scope="module")
def responses():
    out = {}
    for l1 in (False, True):
        t, rpy, ua = step_torque_response(FlightControllerParams().native, enable_l1=l1,
                                          torque_B=(TORQUE, 0.0, 0.0), t_step=0.5, t_end=10.0)
        out[l1] = (t, rpy, ua)
    return out


def test_l1_cuts_the_peak_fivefold_and_recovers_three_times_sooner(responses):
    tb, rb, _ = responses[False]
    tl, rl, ual = responses[True]
    pk_b, rec_b = peak_and_recovery(tb, rb[:, 0], 0.5)
    pk_l, rec_l = peak_and_recovery(tl, rl[:, 0], 0.5)
    print(f"\nbaseline: peak {np.degrees(pk_b):.3f} deg, recovery {rec_b:.3f} s; "
          f"L1: peak {np.degrees(pk_l):.3f} deg, recovery {rec_l:.3f} s; "
          f"peak ratio {pk_b / pk_l:.2f}, recovery ratio {rec_b / rec_l:.2f}")
    assert pk_b / pk_l >= 5.0
    assert rec_b / rec_l >= 3.0
    # the figures docs/control.md quotes
    assert np.degrees(pk_b) == pytest.approx(3.17, abs=0.05)
    assert np.degrees(pk_l) == pytest.approx(0.343, abs=0.01)
    # the torque is about x: pitch and yaw stay quiet
    assert np.abs(rl[:, 1:]).max() < 1e-6 and np.abs(rb[:, 1:]).max() < 1e-6
    # the augmentation ends up carrying the disturbance: u_a -> -19.6 mN m
    assert ual[-1, 0] == pytest.approx(-TORQUE, rel=0.05)


def test_both_return_to_level(responses):
    # 9.5 s after the step: the baseline is still on its slow attitude-integrator
    # mode (A_m eigenvalue -0.33 1/s), the L1 loop long settled
    assert abs(responses[False][1][-1, 0]) < np.radians(0.1)
    assert abs(responses[True][1][-1, 0]) < np.radians(0.01)
