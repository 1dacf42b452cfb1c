// Dynamixel RX-24F servo (Robotis datasheet: stall torque 2.6 N m and no-load
// speed 126 rpm at 12 V, 2.4 A stall current, 0.29 deg resolution over 300 deg,
// RS-485 bus). Its internal position loop is the Dynamixel compliance
// controller: error e = goal - theta (both on the 0.29 deg grid); inside the
// compliance margin no drive; outside, duty d = sign(e) min(limit, max(punch,
// (|e| - margin) / slope)). The geared DC motor gives the output torque
//   tau = tau_s(V) (d - omega / omega_0(V)),  |tau| <= limit tau_s(V),
// with tau_s, omega_0 and the stall current proportional to the supply voltage
// (DC-motor line), so the speed cannot exceed omega_0(V) without an external
// load driving it. Goals arrive over the bus at its own rate (held in between).
#pragma once

#include <algorithm>
#include <cmath>

#include "dq_servo_bus.h"  // DQ_SB_RX24F_STALL_TORQUE_NM_D: the firmware's servo bus driver's figure

namespace dqp {

struct ServoParams {
  double stall_torque = DQ_SB_RX24F_STALL_TORQUE_NM_D;  // at v_ref [N m] (2.6)
  double no_load_speed = 13.195;  // at v_ref [rad/s] (126 rpm)
  double stall_current = 2.4;     // at v_ref [A]
  double idle_current = 0.05;     // [A]
  double v_ref = 12.0;            // [V]
  double resolution = 0.005061;   // 0.29 deg [rad]
  double compliance_margin = 0.005061;  // 1 step [rad]
  double compliance_slope = 0.16196;    // 32 steps [rad]
  double punch = 0.03128;         // 32/1023 of full duty [-]
  double torque_limit = 1.0;      // fraction of stall torque [-]
  double bus_rate_hz = 100.0;
  // Present load (control table 40-41): 10 bits of magnitude, 1023 = load_full_scale, and a
  // direction bit; read over the bus with the present position. Gaussian noise of std
  // load_noise [N m] on the torque before the quantisation (not with perfect sensors).
  double load_full_scale = DQ_SB_RX24F_STALL_TORQUE_NM_D;  // [N m]: the stall torque
  double load_noise = 0.00254;   // [N m]
  bool read_load = false;        // the controller reads the present load (else NaN: none)
};

struct ServoOutput {
  double torque;   // on the joint [N m]
  double current;  // from the pack [A]
  double duty;     // [-]
};

inline double servo_quantize(const ServoParams& p, double x) {
  return p.resolution > 0 ? std::nearbyint(x / p.resolution) * p.resolution : x;
}

inline ServoOutput servo_torque(const ServoParams& p, double goal, double theta, double omega, double v) {
  const double scale = std::max(v, 0.0) / p.v_ref;
  const double tau_s = p.stall_torque * scale;
  const double omega_0 = std::max(p.no_load_speed * scale, 1e-9);
  const double e = servo_quantize(p, goal) - servo_quantize(p, theta);
  double d = 0;
  const double ae = std::fabs(e);
  if (ae > p.compliance_margin) {
    d = std::min(p.torque_limit, std::max(p.punch, (ae - p.compliance_margin) / p.compliance_slope));
    if (e < 0) d = -d;
  }
  const double lim = p.torque_limit * tau_s;
  const double tau = std::min(lim, std::max(-lim, tau_s * (d - omega / omega_0)));
  ServoOutput out;
  out.torque = tau;
  out.duty = d;
  out.current = p.idle_current + (tau_s > 0 ? p.stall_current * scale * std::fabs(tau) / tau_s : 0.0);
  return out;
}

// The present-load register as the controller reads it back [N m]: the torque the servo
// delivers on its joint (ServoOutput::torque, positive along +theta) plus noise, its
// magnitude quantised to 10 bits of load_full_scale and clipped at 1023, its sign kept.
inline double servo_load_reading(const ServoParams& p, double torque, double noise) {
  const double x = torque + noise;
  if (!(p.load_full_scale > 0)) return x;
  const double lsb = p.load_full_scale / 1023.0;
  const double n = std::min(1023.0, std::nearbyint(std::fabs(x) / lsb));
  return x < 0 ? -n * lsb : n * lsb;
}

}  // namespace dqp
