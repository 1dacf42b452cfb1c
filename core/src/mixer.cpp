#include "dq/mixer.hpp"

#include <algorithm>
#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Mat4 mixer_matrix(const QuadParams& q) {
  Mat4 A;
  for (int i = 0; i < 4; ++i) {
    const Vec3 r = rotor_position(q, i);
    A(0, i) = q.k_F;
    A(1, i) = q.k_F * r.y();   // roll:  y_i F_i
    A(2, i) = -q.k_F * r.x();  // pitch: -x_i F_i
    A(3, i) = -rotor_spin(i) * q.k_Q;  // yaw: drag torque of a CCW rotor is -z
  }
  return A;
}

DQ_COLD Mat4 mixer_inverse(const QuadParams& q) {
  // Closed form (thesis 3.1.4): columns scale as 1/(4kF), 1/(4 kF s), 1/(4 kQ), s = L/sqrt2.
  const real s = q.arm_length / std::sqrt(real(2));
  Mat4 Ai;
  for (int i = 0; i < 4; ++i) {
    const Vec3 r = rotor_position(q, i);
    Ai(i, 0) = 1 / (4 * q.k_F);
    Ai(i, 1) = (r.y() / s) / (4 * q.k_F * s);
    Ai(i, 2) = -(r.x() / s) / (4 * q.k_F * s);
    Ai(i, 3) = -rotor_spin(i) / (4 * q.k_Q);
  }
  return Ai;
}

Vec4 mixer_wrench(const QuadParams& q, const Vec4& omega) {
  return mixer_matrix(q) * omega.cwiseProduct(omega);
}

MixerOutput mixer_update(const MixerParams& p, const Vec4& wrench) {
  return mixer_update(p, mixer_matrix(p.quad), mixer_inverse(p.quad), wrench);
}

MixerOutput mixer_update(const MixerParams& p, const Mat4& A, const Mat4& Ai, const Vec4& wrench) {
  MixerOutput o;
  mixer_update_into(p, A, Ai, wrench, o);
  return o;
}

namespace {
// A non-finite wrench: idle speeds (out of the step's line)
DQ_COLD __attribute__((noinline)) void mixer_idle(const QuadParams& q, const Mat4& A, MixerOutput& o) {
  o = MixerOutput{};
  o.omega.setConstant(q.omega_min);
  o.omega_norm = o.omega / q.omega_max;
  o.wrench_achieved = A * o.omega.cwiseProduct(o.omega);
  o.saturated = true;
  o.thrust_limited = true;
  o.rp_scale = 0;
  o.yaw_scale = 0;
}
}  // namespace

// Every field of o written once, at the end (no default-constructed output copied first).
void mixer_update_into(const MixerParams& p, const Mat4& A, const Mat4& Ai, const Vec4& wrench, MixerOutput& o) {
  const QuadParams& q = p.quad;
  if (!wrench.allFinite()) return mixer_idle(q, A, o);
  const real nmin = q.omega_min * q.omega_min, nmax = q.omega_max * q.omega_max;
  // n = A^-1 u, split into collective, roll/pitch and yaw parts
  const real c0 = Ai(0, 0) * wrench[0];
  Vec4 n_rp = Ai.col(1) * wrench[1] + Ai.col(2) * wrench[2];
  const Vec4 n_y = Ai.col(3) * wrench[3];
  const real span = nmax - nmin;
  // 1. roll/pitch alone must fit in the band
  const real rp_spread = n_rp.maxCoeff() - n_rp.minCoeff();
  real c = c0, rp_scale = 1, yaw_scale = 1;
  bool thrust_limited;
  if (rp_spread > span) {
    rp_scale = span / rp_spread;
    n_rp *= rp_scale;
    c = nmin - n_rp.minCoeff();  // centred: fills the band exactly
    thrust_limited = true;
    yaw_scale = 0;
  } else {
    // 2. collective moved to keep roll/pitch whole
    const real c_lo = nmin - n_rp.minCoeff(), c_hi = nmax - n_rp.maxCoeff();
    c = std::min(std::max(c0, c_lo), c_hi);
    thrust_limited = c != c0;
    // 3. yaw scaled last: largest k in [0,1] with nmin <= c + n_rp + k n_y <= nmax
    // (the smallest ratio num / den, den > 0, chosen by cross-multiplying: one division)
    real num = 1, den = 1;
    for (int i = 0; i < 4; ++i) {
      const real base = c + n_rp[i];
      real a, b;
      if (n_y[i] > 0) {
        a = nmax - base;
        b = n_y[i];
      } else if (n_y[i] < 0) {
        a = base - nmin;  // (nmin - base) / n_y
        b = -n_y[i];
      } else {
        continue;
      }
      if (a * den < num * b) {
        num = a;
        den = b;
      }
    }
    yaw_scale = std::max(real(0), num / den);
  }
  Vec4 n = Vec4::Constant(c) + n_rp + yaw_scale * n_y;
  n = n.cwiseMax(nmin).cwiseMin(nmax);  // rounding only
  o.omega = n.cwiseSqrt();
  o.omega_norm = o.omega * (1 / q.omega_max);
  o.wrench_achieved = A * n;
  o.rp_scale = rp_scale;
  o.yaw_scale = yaw_scale;
  o.thrust_limited = thrust_limited;
  o.saturated = thrust_limited || rp_scale < 1 || yaw_scale < 1;
}

real esc_command(real omega, real omega_max, real voltage, real v_nominal) {
  const real u = omega / (omega_max * std::max(voltage, real(1)) / v_nominal);
  return std::isfinite(u) ? std::clamp(u, real(0), real(1)) : real(0);
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
