import dataclasses

import numpy as np
import pytest

from deltaquad import _core
from deltaquad.control import FlightControllerParams, L1Params, PidParams
from deltaquad.params import describe


def _walk(obj, prefix=""):
    for r in describe(obj):
        yield prefix + r["name"], r
        v = r["value"]
        if dataclasses.is_dataclass(v):
            yield from _walk(v, prefix + r["name"] + ".")


def test_every_field_has_unit_and_source():
    rows = list(_walk(FlightControllerParams()))
    assert len(rows) > 60
    for name, r in rows:
        assert r["unit"] and r["source"], name


def _pid_eq(a, b):
    return all(getattr(a, f) == pytest.approx(getattr(b, f), rel=1e-12) for f in
               ("kp", "ki", "kd", "tau_d", "i_limit", "out_limit"))


def test_python_defaults_mirror_the_core_reference():
    py = FlightControllerParams().native
    core = _core.reference_flight_controller_params()
    for i in range(3):
        assert _pid_eq(py.attitude.axis[i].angle, core.attitude.axis[i].angle), i
        assert _pid_eq(py.attitude.axis[i].rate, core.attitude.axis[i].rate), i
        assert _pid_eq(py.position.axis[i], core.position.axis[i]), i
    for f in ("mass", "gravity", "tilt_max", "thrust_max"):
        assert getattr(py.position, f) == pytest.approx(getattr(core.position, f), rel=1e-12), f
    for f in ("omega_c", "leak", "u_limit", "Ts"):
        assert getattr(py.l1, f) == pytest.approx(getattr(core.l1, f), rel=1e-12), f
    for f in ("omega_n", "zeta", "rate_max", "acc_max"):
        assert getattr(py.ctf.servo, f) == pytest.approx(getattr(core.ctf.servo, f)), f
    for f in ("upper_arm_mass", "upper_arm_com", "upper_arm_inertia", "lower_link_mass", "lower_link_inertia",
              "platform_mass", "payload_mass"):
        assert getattr(py.ctf.inertia, f) == pytest.approx(getattr(core.ctf.inertia, f)), f
    np.testing.assert_allclose(py.ctf.mount_B, core.ctf.mount_B)
    assert py.ctf.model == core.ctf.model and py.ctf.inertia_cancellation == core.ctf.inertia_cancellation
    np.testing.assert_allclose(py.inertia_total, core.inertia_total, rtol=1e-12)
    for f in ("mass", "arm_length", "k_F", "k_Q", "omega_max", "omega_min", "motor_tau"):
        assert getattr(py.quad, f) == pytest.approx(getattr(core.quad, f)), f
    for f in ("att_rate_hz", "pos_rate_hz", "servo_rate_hz", "sensor_timeout", "enable_position", "enable_ctf",
              "enable_l1", "enable_ee_hold", "enable_com_hold", "com_hold_tau"):
        assert getattr(py, f) == getattr(core, f), f
    assert py.ee_hold.max_correction == pytest.approx(core.ee_hold.max_correction)
    assert FlightControllerParams().ee_max_correction == pytest.approx(core.ee_hold.max_correction)


def test_bad_parameters_are_rejected_by_name():
    with pytest.raises(ValueError, match="PidParams"):
        PidParams(kp=-1.0).native
    with pytest.raises(ValueError, match="model"):
        dataclasses.replace(FlightControllerParams().ctf, model="magic").native
    # an L1 design whose reference model is not Hurwitz (kI2 = 0 leaves a free integrator)
    from deltaquad.control import AttitudeAxisParams, AttitudeParams, FlightController
    ax = AttitudeAxisParams(angle=dataclasses.replace(AttitudeAxisParams().angle, ki=0.0))
    with pytest.raises(ValueError, match="singular"):
        FlightController(FlightControllerParams(attitude=AttitudeParams(roll=ax)))
    assert L1Params().Ts == pytest.approx(1 / FlightControllerParams().att_rate_hz)
