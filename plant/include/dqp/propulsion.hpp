// Propulsion, per rotor: ESC command -> rotor speed (first-order lag, maximum
// speed set by the battery voltage) -> thrust and drag torque scaled with air
// density; the current the motors draw; quadratic body drag in the relative
// wind. The rotor layout and k_F, k_Q, omega_max, omega_min, motor_tau come from
// dq::QuadParams (core/include/dq/quadrotor.hpp), passed in by Python; the
// mixer that produces the commands is the controller's (core/, thesis 3.1.4).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace dqp {

struct PropulsionParams {
  double k_F = 3.0e-6;              // thrust coefficient at rho_ref [N/(rad/s)^2]
  double k_Q = 4.8e-8;              // drag-torque coefficient at rho_ref [N m/(rad/s)^2]
  double rho_ref = 1.225;           // air density at which k_F, k_Q hold [kg/m^3]
  double motor_tau = 0.035;         // rotor speed time constant [s]
  double omega_min = 100.0;         // armed idle speed [rad/s]
  double omega_max = 1400.0;        // full-throttle speed at v_nominal [rad/s]
  double v_nominal = 11.1;          // pack voltage at which omega_max holds [V]
  double efficiency = 0.75;         // shaft power / electrical power, motor + ESC [-]
  double drag_area[3] = {0.02, 0.02, 0.05};  // C_D A along body x, y, z [m^2]
};

struct RotorState {
  double omega[4] = {0, 0, 0, 0};  // rotor speeds [rad/s]
};

struct RotorOutput {
  double thrust[4];   // along +z_B [N]
  double torque[4];   // drag torque magnitude [N m] (sign: -spin_i about z_B)
  double current;     // total motor current drawn from the pack [A]
};

// Steady-state speed of a command u in [0, 1] at pack voltage v [V]:
// omega_ss = max(omega_min, u * omega_max * v / v_nominal) (back-EMF limit ~ V).
inline double rotor_speed_target(const PropulsionParams& p, double u, double v) {
  const double u_c = std::min(1.0, std::max(0.0, u));
  return std::max(p.omega_min, u_c * p.omega_max * std::max(v, 0.0) / p.v_nominal);
}

// One step dt [s]: exact solution of tau domega/dt = omega_ss - omega over dt
// with omega_ss held; thrust = k_F (rho/rho_ref) omega^2, torque = k_Q (rho/rho_ref)
// omega^2; current = sum k_Q omega^3 / (efficiency v).
inline RotorOutput propulsion_step(const PropulsionParams& p, RotorState& s, const double u[4], double v,
                                   double rho, double dt) {
  RotorOutput out{};
  const double a = 1.0 - std::exp(-dt / p.motor_tau);
  const double scale = rho / p.rho_ref;
  double shaft_power = 0;
  for (int i = 0; i < 4; ++i) {
    const double target = rotor_speed_target(p, u[i], v);
    s.omega[i] += a * (target - s.omega[i]);
    const double w2 = s.omega[i] * s.omega[i];
    out.thrust[i] = p.k_F * scale * w2;
    out.torque[i] = p.k_Q * scale * w2;
    shaft_power += out.torque[i] * s.omega[i];
  }
  out.current = shaft_power / (p.efficiency * std::max(v, 1.0));
  return out;
}

// Body drag in B [N]: F = -1/2 rho |v_rel| diag(C_D A) v_rel, v_rel = v - wind (B).
inline Eigen::Vector3d body_drag(const PropulsionParams& p, const Eigen::Vector3d& v_rel_B, double rho) {
  const double s = -0.5 * rho * v_rel_B.norm();
  return {s * p.drag_area[0] * v_rel_B.x(), s * p.drag_area[1] * v_rel_B.y(), s * p.drag_area[2] * v_rel_B.z()};
}

}  // namespace dqp
