"""The CTF's servo-aware model is identified on the plant's RX-24F model (docs/control.md):
re-identify and check the defaults the core ships agree with it."""

import math

import numpy as np

from deltaquad import _core
from deltaquad.control import servo_id
from deltaquad.control.params import ArmFeedforwardParams


def test_identified_servo_model_is_the_default():
    r = servo_id.identify()
    d = ArmFeedforwardParams()
    assert abs(r.omega_n - d.servo.omega_n) < 2.0
    assert abs(r.zeta - d.servo.zeta) < 0.03
    assert abs(d.servo_lead - servo_id.move_lag(10.0)) < 2e-3
    # the core's reference parameters carry the same numbers
    ref = _core.reference_flight_controller_params().arm_ff
    assert ref.servo.omega_n == d.servo.omega_n and ref.servo.zeta == d.servo.zeta
    assert ref.servo_lead == d.servo_lead and ref.preview_lead == d.preview_lead
    # the fit is better than the thesis-style guess (40 rad/s, 0.8) on the same steps
    for a, th, model in r.steps:
        g = np.full(len(th), a)
        g[: int(round(0.01 / servo_id.CTRL_DT))] = 0.0
        guess = servo_id.core_model(g, 40.0, 0.8)
        if a >= math.radians(5):
            assert np.sqrt(np.mean((model - th) ** 2)) < np.sqrt(np.mean((guess - th) ** 2))
    # the bench itself: a 10 deg step settles within a compliance margin + one step
    th = servo_id.bench(np.full(600, math.radians(10.0)))
    assert abs(th[-1] - math.radians(10.0)) < 2 * math.radians(300 / 1023)


def test_move_lag_shrinks_with_amplitude():
    lags = [servo_id.move_lag(a) for a in (5.0, 10.0, 20.0)]
    assert lags[0] > lags[1] > lags[2] > 0.015
