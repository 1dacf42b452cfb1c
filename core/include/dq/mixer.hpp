// Motor mixer (Haberfeld 2017, 3.1.4) with prioritised saturation.
//
// Rotor i's thrust is k_F w_i^2, so the mixer works in n_i = w_i^2:
//   [u_f, u_phi, u_theta, u_psi]^T = A n,   A rows (layout of quadrotor.hpp):
//   u_f     = k_F sum n_i
//   u_phi   = k_F sum y_i n_i          (y_i = -, -, +, + times L/sqrt2)
//   u_theta = -k_F sum x_i n_i         (x_i = +, -, -, + times L/sqrt2)
//   u_psi   = -k_Q sum spin_i n_i      (spin_i = +, -, +, -)
// which is the thesis' A; n = A^-1 u, then w_i = sqrt(n_i).
//
// Saturation, n_i in [omega_min^2, omega_max^2]: attitude first.
//  1. roll/pitch: if their spread alone does not fit, they are scaled down
//     (rp_scale < 1) and the collective is centred;
//  2. collective thrust is moved (usually reduced) as far as needed to keep
//     roll/pitch whole (thrust_limited);
//  3. yaw is scaled last (yaw_scale < 1) to fit what is left.
// Output: rotor speed commands w_i [rad/s] (and normalised w_i / omega_max),
// plus the wrench actually achieved.
#pragma once

#include "dq/quadrotor.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct MixerParams {
  QuadParams quad;  // k_F, k_Q, arm_length, omega_min, omega_max
};

struct MixerOutput {
  Vec4 omega = Vec4::Zero();         // rotor speed commands [rad/s]
  Vec4 omega_norm = Vec4::Zero();    // omega / omega_max [-]
  Vec4 wrench_achieved = Vec4::Zero();  // [u_f N, u_phi, u_theta, u_psi N m] from the commanded speeds
  real rp_scale = 1;     // factor applied to roll/pitch torque (1 = whole)
  real yaw_scale = 1;    // factor applied to yaw torque (1 = whole)
  bool thrust_limited = false;  // collective moved to keep attitude authority
  bool saturated = false;       // any of the above
};

// A (eq. 3.1.4) and its inverse for the given airframe.
Mat4 mixer_matrix(const QuadParams& q);
Mat4 mixer_inverse(const QuadParams& q);

// wrench = [u_f, u_phi, u_theta, u_psi]. A non-finite wrench gives idle
// speeds and saturated = true.
MixerOutput mixer_update(const MixerParams& p, const Vec4& wrench);
// The same with A = mixer_matrix(p.quad) and Ai = mixer_inverse(p.quad) made once by the
// caller (a loop at a fixed airframe).
MixerOutput mixer_update(const MixerParams& p, const Mat4& A, const Mat4& Ai, const Vec4& wrench);
// The same written into o (every field), for a caller that keeps it (no copy per step).
void mixer_update_into(const MixerParams& p, const Mat4& A, const Mat4& Ai, const Vec4& wrench, MixerOutput& o);

// Forward map: wrench produced by rotor speeds omega.
Vec4 mixer_wrench(const QuadParams& q, const Vec4& omega);

// ESC command for rotor speed omega [rad/s]: the ESC's speed map
// omega = u omega_max V / v_nominal (speed proportional to the command and the
// pack voltage V), inverted: u = omega / (omega_max max(V, 1 V) / v_nominal),
// clipped to [0, 1]; a non-finite result gives 0 (no NaN reaches a motor).
real esc_command(real omega, real omega_max, real voltage, real v_nominal);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
