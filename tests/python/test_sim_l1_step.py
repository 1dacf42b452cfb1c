"""The step-torque experiment in the MuJoCo simulator (scenarios/l1_step_baseline.toml,
scenarios/l1_step_l1.toml): at hover with the Delta at rest and the position loop
holding, a step of unknown body torque 0.025 kg * 9.81 m/s^2 * 0.08 m = 19.6 mN m
about body x. With L1 the peak roll deviation must be <= 1/5 of the baseline's and
the recovery (back within 10 % of the run's own peak) >= 3x sooner.

Perfect sensors: the criterion as stated. All sensor models on: the peak ratio is
asserted on the paired difference (same seed without the torque subtracted); the
recovery criterion is below the noise floor of the L1 run there (see docs/control.md),
so the recovery ratio is only reported.
"""

import numpy as np
import pytest

from deltaquad.studies.step_torque import euler_zyx, l1_step_experiment, peak_and_recovery

TORQUE = 0.025 * 9.81 * 0.08


@pytest.fixture(scope="module")
def perfect(tmp_path_factory):
    return l1_step_experiment(tmp_path_factory.mktemp("l1_step"), perfect_sensors=True)


def test_scenarios_carry_the_payload_torque(perfect):
    assert perfect["torque_B"] == pytest.approx([TORQUE, 0.0, 0.0], rel=1e-3)


def test_l1_peak_fivefold_and_recovery_threefold_in_the_simulator(perfect):
    b, l1 = perfect["baseline"], perfect["l1"]
    print(f"\nMuJoCo, perfect sensors: baseline peak {b['peak_deg']:.3f} deg, recovery {b['recovery_s']:.3f} s; "
          f"L1 peak {l1['peak_deg']:.3f} deg, recovery {l1['recovery_s']:.3f} s; "
          f"ratios {perfect['peak_ratio']:.2f}, {perfect['recovery_ratio']:.2f}")
    assert perfect["peak_ratio"] >= 5.0
    assert perfect["recovery_ratio"] >= 3.0
    # the figures docs/control.md quotes
    assert b["peak_deg"] == pytest.approx(4.90, abs=0.05)
    assert l1["peak_deg"] == pytest.approx(0.380, abs=0.01)
    # a torque about x: pitch and yaw stay quiet; both end near level
    assert b["other_axes_peak_deg"] < 1e-3 and l1["other_axes_peak_deg"] < 1e-3
    assert l1["end_dev_deg"] < 0.02 and b["end_dev_deg"] < 0.15


def test_l1_peak_fivefold_with_every_sensor_model_on(tmp_path):
    r = l1_step_experiment(tmp_path, perfect_sensors=False)
    print(f"\nMuJoCo, all models on (paired): baseline {r['baseline']['peak_deg']:.3f} deg / "
          f"{r['baseline']['recovery_s']:.2f} s, L1 {r['l1']['peak_deg']:.3f} deg / {r['l1']['recovery_s']:.2f} s")
    assert r["peak_ratio"] >= 5.0
    # the baseline's response is far above the noise: same figures as noise-free within 2 %
    assert r["baseline"]["peak_deg"] == pytest.approx(4.90, rel=0.02)


def test_peak_and_recovery_closed_form():
    # dev = e^{-t/tau}: peak 1 at the step, back within 10 % at tau ln 10
    t = np.arange(0.0, 5.0, 1e-3)
    dev = np.where(t >= 1.0, np.exp(-(t - 1.0) / 0.5), 0.0)
    pk, tpk, rec = peak_and_recovery(t, dev, 1.0)
    assert pk == pytest.approx(1.0) and tpk == pytest.approx(0.0)
    assert rec == pytest.approx(0.5 * np.log(10.0), abs=2e-3)


def test_euler_zyx_of_a_pure_roll():
    a = 0.3
    rpy = euler_zyx(np.cos(a / 2), np.sin(a / 2), 0.0, 0.0)
    assert np.allclose(rpy, [[a, 0.0, 0.0]])
