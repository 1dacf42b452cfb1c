// The core FlightController behind ControllerPort (see flight_controller_port.hpp).
#include "dqp/flight_controller_port.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "dq/delta_kinematics.hpp"
#include "dq/mixer.hpp"
#include "dq/rotation.hpp"

namespace dqp {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

FlightControllerPort::FlightControllerPort(const dq::FlightControllerParams& p, const FcPortConfig& cfg)
    : cfg_(cfg), volt_(cfg.v_nominal) {
  if (!(cfg_.omega_max > 0) || !(cfg_.v_nominal > 0) || !std::isfinite(cfg_.gravity))
    throw std::invalid_argument("FlightControllerPort: omega_max, v_nominal must be > 0, gravity finite");
  const dq::Status st = fc_.init(p);
  if (st != dq::Status::ok)
    throw std::invalid_argument(std::string("FlightControllerPort: FlightController init failed: ") +
                                dq::status_name(st));
  if (cfg_.arm == FcArm::serial && cfg_.serial_ctf) {
    if (dq::validate(cfg_.serial.arm) != dq::Status::ok)
      throw std::invalid_argument("FlightControllerPort: invalid serial-arm model");
    fc_.set_arm_model(dq::ArmReactionModel{dq::serial_arm_reaction, &cfg_.serial});
    fc_.set_ee_serial(&cfg_.serial.arm);  // the end-effector hold, when enabled, holds the tool point
  } else if (cfg_.arm == FcArm::serial && p.enable_ee_hold) {
    throw std::invalid_argument("FlightControllerPort: the serial arm's end-effector hold needs the serial-arm model");
  }
}

void FlightControllerPort::reset() {
  fc_.reset();
  dq::health_reset(hs_);
  health_flags_ = 0;
  last_ = dq::FlightControllerOutput{};
  stepped_ = false;
  volt_ = cfg_.v_nominal;
}

void FlightControllerPort::step(const ControllerInput& in, ControllerOutput& out) {
  const dq::Mat3 R = dq::rotation_from_quat(dq::Vec4(in.quat_WB[0], in.quat_WB[1], in.quat_WB[2], in.quat_WB[3]));
  att_ = dq::euler_from_rotation(R);  // eq. 3.1 (ZYX): roll, pitch, yaw
  dq::Sensors s;
  s.pos_W = dq::Vec3(in.pos_W[0], in.pos_W[1], in.pos_W[2]);
  s.vel_W = dq::Vec3(in.vel_W[0], in.vel_W[1], in.vel_W[2]);
  s.att = att_;
  s.rate_B = dq::Vec3(in.omega_B[0], in.omega_B[1], in.omega_B[2]);
  // a_B = f_B + R_WB^T g_W, g_W = (0, 0, -g): R^T g = -g (R20, R21, R22)
  const double g = cfg_.gravity;
  s.accel_B = dq::Vec3(in.accel_B[0] - g * R(2, 0), in.accel_B[1] - g * R(2, 1), in.accel_B[2] - g * R(2, 2));
  if (cfg_.arm != FcArm::none) {
    s.theta_meas = dq::Vec3(in.arm_angle[0], in.arm_angle[1], in.arm_angle[2]);
    // the present loads: the payload estimate's static model is the Delta's
    if (cfg_.arm == FcArm::delta) s.tau_load = dq::Vec3(in.arm_load[0], in.arm_load[1], in.arm_load[2]);
  }
  dq::Setpoints sp;
  sp.pos_W = dq::Vec3(in.sp_pos_W[0], in.sp_pos_W[1], in.sp_pos_W[2]);
  sp.vel_W = dq::Vec3(in.sp_vel_W[0], in.sp_vel_W[1], in.sp_vel_W[2]);
  sp.acc_W = dq::Vec3(in.sp_acc_W[0], in.sp_acc_W[1], in.sp_acc_W[2]);
  sp.yaw = in.sp_yaw;
  sp.torque_ff_B = dq::Vec3(in.sp_torque_ff_B[0], in.sp_torque_ff_B[1], in.sp_torque_ff_B[2]);
  sp.force_ff_B = dq::Vec3(in.sp_force_ff_B[0], in.sp_force_ff_B[1], in.sp_force_ff_B[2]);
  const dq::Vec3 ahead_sp(in.sp_arm_ahead[0], in.sp_arm_ahead[1], in.sp_arm_ahead[2]);
  const dq::Vec3 arm_sp(in.sp_arm[0], in.sp_arm[1], in.sp_arm[2]);
  if (cfg_.arm == FcArm::delta) {
    dq::Vec3 th;
    if (dq::delta_ik(fc_.params().ctf.geom, arm_sp, th, true) != dq::Status::ok) th.setConstant(kNaN);
    sp.theta = th;
    // the preview (NaN when none: IK is not asked)
    if (ahead_sp.allFinite() && dq::delta_ik(fc_.params().ctf.geom, ahead_sp, th, true) == dq::Status::ok)
      sp.theta_ahead = th;
    if (fc_.params().enable_ee_hold) {
      sp.ee_target_W = dq::ee_target_from_setpoint(sp.pos_W, in.sp_yaw, fc_.params().ee_hold.delta_mount_B, arm_sp);
    }
  } else if (cfg_.arm == FcArm::serial) {
    sp.theta = arm_sp;
    sp.theta_ahead = ahead_sp;
    if (fc_.params().enable_ee_hold && cfg_.serial_ctf) {
      // the tool point the joint setpoint puts in D, seen from the position setpoint
      const dq::Vec3 tool_D = dq::serial_fk(cfg_.serial.arm, arm_sp);
      sp.ee_target_W = dq::ee_target_from_setpoint(sp.pos_W, in.sp_yaw, cfg_.serial.mount_B, tool_D);
    }
  }
  dq::HealthInput hi;
  hi.dt = in.dt;
  hi.battery_V = in.battery_V;
  hi.pos_W = s.pos_W;
  hi.gyro_B = dq::Vec3(in.gyro_B[0], in.gyro_B[1], in.gyro_B[2]);
  hi.accel_B = dq::Vec3(in.accel_B[0], in.accel_B[1], in.accel_B[2]);
  hi.arm_angle = dq::Vec3(in.arm_angle[0], in.arm_angle[1], in.arm_angle[2]);
  hi.arm_cmd = last_.theta_cmd;
  hi.has_arm = cfg_.arm != FcArm::none && stepped_;
  hi.sp_pos_W = sp.pos_W;
  hi.sp_yaw = sp.yaw;
  hi.arm_sp = sp.theta;
  hi.centre_arm = cfg_.arm == FcArm::delta;
  hi.imu_period = in.imu_period;
  hi.mocap_period = in.mocap_period;
  hi.radio_period = in.radio_period;
  hi.mocap_fixes = in.mocap_fixes;
  hi.radio_packets = in.radio_packets;
  const dq::HealthOutput ho = dq::health_update(hp_, hs_, hi);
  health_flags_ = ho.flags;
  if (ho.hold) {  // where the vehicle was told to be, still; no feedforward of a motion
    sp.pos_W = ho.hold_W;
    sp.yaw = ho.hold_yaw;
    sp.vel_W.setZero();
    sp.acc_W.setZero();
    sp.torque_ff_B.setZero();
    sp.force_ff_B.setZero();
    sp.theta_ahead.setConstant(kNaN);
  }
  if (ho.landing) {
    sp.pos_W = ho.land_sp_W;
    sp.vel_W = ho.land_vel_W;
    sp.acc_W.setZero();
  }
  if (ho.arm_frozen) sp.theta = ho.frozen_cmd;
  last_ = fc_.step(in.dt, s, sp);
  stepped_ = true;
  // ESC commands (dq::esc_command); a non-finite voltage reading: the last
  // finite one (V_nominal before any)
  if (std::isfinite(in.battery_V)) volt_ = in.battery_V;
  for (int i = 0; i < 4; ++i) out.motor_cmd[i] = dq::esc_command(last_.omega[i], cfg_.omega_max, volt_, cfg_.v_nominal);
  for (int i = 0; i < 3; ++i) out.servo_goal[i] = cfg_.arm == FcArm::none ? 0.0 : last_.theta_cmd[i];
}

bool FlightControllerPort::telemetry(double* r) const {
  if (!stepped_) return false;
  const dq::Telemetry& t = last_.telemetry;
  for (int i = 0; i < 3; ++i) {
    r[i] = t.torque_baseline_B[i];
    r[3 + i] = t.torque_ff_B[i];
    r[6 + i] = t.torque_l1_B[i];
    r[9 + i] = t.torque_cmd_B[i];
    r[13 + i] = t.att_cmd[i];
    r[19 + i] = t.ctf.torque_arm_B[i];
    r[22 + i] = att_[i];
  }
  r[12] = t.thrust_cmd;
  r[16] = double(t.flags | health_flags_);
  r[17] = t.l1[0].sigma_m;
  r[18] = t.l1[1].sigma_m;
  r[25] = t.payload.mass;
  for (int i = 0; i < 3; ++i) r[26 + i] = t.force_ff_B[i];
  return true;
}

}  // namespace dqp
