"""The Crazyflie out-of-tree controller glue (firmware/crazyflie/src) compiled on the host
against minimal stand-ins of the firmware's stabilizer_types.h and controller.h
(tests/firmware/cf_standin, types only), the controller behind it replaced by a recorder:
each unit conversion (gyro deg/s, accelerometer g, legacy pitch sign, yaw deg), the 1 kHz
call against our 500 Hz step, the output mode, the servos' readings passed as theta_meas; and the generated parameter file is current."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CF = ROOT / "firmware" / "crazyflie" / "src"


@pytest.fixture(scope="module")
def glue(tmp_path_factory):
    cc = shutil.which("gcc") or shutil.which("cc")
    exe = tmp_path_factory.mktemp("cf") / "cf_glue_test"
    cmd = [cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "tests/firmware/cf_standin"),
           "-I", str(ROOT / "firmware/include"), "-I", str(CF), str(CF / "dq_cf_controller.c"),
           str(CF / "dq_cf_params.c"), str(ROOT / "firmware/src/dq_servo_bus.c"),
           str(ROOT / "tests/firmware/cf_glue_test.c"), "-lm", "-o", str(exe)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (ln.split("=") for ln in out.split())}


def test_gyro_degrees_per_second_to_radians(glue):
    assert glue["rate_x"] == pytest.approx(1.0, rel=1e-6)
    assert glue["rate_y"] == pytest.approx(-0.5, rel=1e-6)


def test_accelerometer_in_g_to_kinematic_acceleration(glue):
    # level: 0.5 g forward specific force is 4.905 m/s^2; 1 g up is gravity, a_z = 0
    assert glue["acc_level_x"] == pytest.approx(0.5 * 9.81, rel=1e-6)
    assert glue["acc_level_z"] == pytest.approx(0.0, abs=1e-5)
    # tilted and at rest: the reading is gravity alone, the kinematic acceleration vanishes
    assert glue["acc_rest_tilted_norm"] == pytest.approx(0.0, abs=1e-5)


def test_legacy_pitch_is_inverted_angles_in_radians(glue):
    assert glue["pitch"] == pytest.approx(-math.radians(10.0), rel=1e-6)
    assert glue["roll"] == pytest.approx(math.radians(20.0), rel=1e-6)
    assert glue["yaw"] == pytest.approx(math.pi / 2, rel=1e-6)
    assert glue["sp_yaw"] == pytest.approx(math.pi / 2, rel=1e-6)


def test_1khz_calls_run_our_500hz_step_and_hold_between(glue):
    assert glue["init_ok"] == 1
    assert glue["steps_per_10_ticks"] == 5
    assert glue["output_changes"] == 5
    assert glue["dt"] == pytest.approx(0.002)
    assert glue["mode"] == 2  # controlModeForce
    # normalizedForces carry the step's omega / omega_max (the 5th step's)
    assert glue["force0"] == pytest.approx(0.1 + 0.05, rel=1e-6)
    assert glue["force3"] == pytest.approx(0.4 + 0.05, rel=1e-6)
    assert glue["bus_bytes"] == 23  # one goal packet on the one servo tick of the 5 steps
    assert glue["idle_steps"] == 0 and glue["idle_force"] == 0.0


def test_servo_readings_reach_the_step_as_theta_meas(glue):
    # the step runs through dq_fc_step_arm; without a reading every theta_meas is NaN
    assert glue["arm_passed"] == 1
    assert glue["arm_nan_before"] == 1
    assert glue["arm_ahead_nan"] == 1 and glue["arm_ff"] == 0.0
    # the bus' readings as they are, a servo without a fresh one stays NaN
    assert glue["arm_theta0"] == 0.25
    assert glue["arm_theta1"] == -0.125
    assert glue["arm_theta2_nan"] == 1
    # the present loads the same way, into tau_load
    assert glue["arm_tau0"] == 1.5
    assert glue["arm_tau1_nan"] == 1


def test_generated_parameters_are_current():
    sys.path.insert(0, str(ROOT / "firmware" / "tools"))
    import gen_cf_params

    assert gen_cf_params.OUT.read_text() == gen_cf_params.render(gen_cf_params.params_blob())
