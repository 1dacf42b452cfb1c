// deltaquad._core: the private extension module. The Pythonic surface lives in
// src/deltaquad/*.py, which wraps these functions.
#include "bindings.hpp"

NB_MODULE(_core, m) {
  m.doc() = "deltaquad flight core (C++), batched numpy in/out. Use the deltaquad package, not this module.";
  dqb::bind_types(m);
  dqb::bind_delta_kinematics(m);
  dqb::bind_delta_dynamics(m);
  dqb::bind_serial_arm(m);
  dqb::bind_quadrotor(m);
  dqb::bind_pid(m);
  dqb::bind_attitude_control(m);
  dqb::bind_position_control(m);
  dqb::bind_mixer(m);
  dqb::bind_l1_adaptive(m);
  dqb::bind_servo_model(m);
  dqb::bind_ctf(m);
  dqb::bind_ee_hold(m);
  dqb::bind_flight_controller(m);
  dqb::bind_firmware(m);
}
