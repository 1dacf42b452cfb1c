#include "dq/arm_feedforward.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "finite.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Status validate(const ArmFeedforwardParams& p) {
  if (validate(p.servo) != Status::ok) return Status::invalid_input;
  const real nonneg[] = {p.preview_lead, p.servo_lead, p.feedback_latency, p.offset_max, p.payload_sigma_mc,
                         p.payload_offset_max};
  for (real v : nonneg)
    if (!std::isfinite(v) || !(v >= 0)) return Status::invalid_input;
  const real pos[] = {p.feedback_rate, p.payload_max, p.payload_tau, p.payload_forget, p.payload_sigma_m,
                      p.static_rate, p.load_rate};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  return Status::ok;
}

DQ_COLD void payload_estimate_reset(const ArmFeedforwardParams& p, PayloadEstimatorState& s) {
  s = PayloadEstimatorState{};
  s.P.setZero();
  s.P(0, 0) = p.payload_sigma_m * p.payload_sigma_m;
  s.P(1, 1) = s.P(2, 2) = p.payload_sigma_mc * p.payload_sigma_mc;
  s.primed = true;
}

namespace {

// One row h of the RLS update with measurement y: the gain P h / (r + h.P h), r the
// residual variance (2 mN m)^2, then theta and P. Scalar, with the sums in Eigen's
// order for three terms (a0 + (a1 + a2)); out of line, once per row (the two rows
// share the code).
__attribute__((noinline)) void rls_row(Mat3& P, Vec3& th, const Vec3& h, real y) {
  real Ph[3];
  for (int i = 0; i < 3; ++i) Ph[i] = P(i, 0) * h[0] + (P(i, 1) * h[1] + P(i, 2) * h[2]);
  const real den = real(4e-6) + (h[0] * Ph[0] + (h[1] * Ph[1] + h[2] * Ph[2]));
  real gain[3];
  for (int i = 0; i < 3; ++i) gain[i] = Ph[i] / den;
  const real e = y - (h[0] * th[0] + (h[1] * th[1] + h[2] * th[2]));
  for (int i = 0; i < 3; ++i) th[i] += gain[i] * e;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) P(i, j) -= gain[i] * Ph[j];
}

}  // namespace

PayloadEstimate payload_estimate_update(const ArmFeedforwardParams& p, PayloadEstimatorState& s,
                                        const Vec3& residual_B, const Vec3& model_payload_B, const Vec3& r_B,
                                        const Vec3& g_B, bool quasi_static, real dt) {
  if (!s.primed) payload_estimate_reset(p, s);
  // y = residual + what the model already attributes to the payload (x, y);
  // regressor phi = r x g_B, and g_z for the offset terms
  const Vec3 phi = r_B.cross(g_B);
  const bool finite = all_finite(residual_B, model_payload_B, r_B, g_B, dt) && dt > 0;
  if (finite) {
    const Vec2 y(residual_B.x() + model_payload_B.x(), residual_B.y() + model_payload_B.y());
    const Vec3 h(phi.x(), phi.y(), g_B.z());
    if (s.samples == 0 && s.static_time == 0) {
      s.y_f = y;
      s.phi_f = h;
    } else {
      const real a = real(1) - std::exp(-dt / p.payload_tau);
      s.y_f += a * (y - s.y_f);
      s.phi_f += a * (h - s.phi_f);
    }
    s.static_time = quasi_static ? s.static_time + dt : real(0);
    // the filtered signals describe a static pose after ~3 filter time constants
    if (s.static_time > 3 * p.payload_tau) {
      const real lam = std::exp(-dt / p.payload_forget);
      Mat3 P = s.P / lam;
      Vec3 th = s.theta;
      rls_row(P, th, Vec3(s.phi_f.x(), 0, s.phi_f.z()), s.y_f[0]);
      rls_row(P, th, Vec3(s.phi_f.y(), -s.phi_f.z(), 0), s.y_f[1]);
      // keep P symmetric (each pair of mirrored elements set to their mean, exactly equal) and
      // within the prior (no wind-up along unexcited directions)
      for (int j = 0; j < 3; ++j)
        for (int i = j + 1; i < 3; ++i) P(i, j) = P(j, i) = real(0.5) * (P(i, j) + P(j, i));
      const real P0[3] = {p.payload_sigma_m * p.payload_sigma_m, p.payload_sigma_mc * p.payload_sigma_mc,
                          p.payload_sigma_mc * p.payload_sigma_mc};
      for (int i = 0; i < 3; ++i)
        if (!(P(i, i) <= P0[i])) {
          const real k = std::sqrt(P0[i] / (P(i, i) > 0 ? P(i, i) : P0[i]));
          for (int j = 0; j < 3; ++j) P(i, j) *= k;
          for (int j = 0; j < 3; ++j) P(j, i) *= k;
        }
      if (all_finite(th, P)) {
        th[0] = std::fmin(std::fmax(th[0], real(0)), p.payload_max);
        s.theta = th;
        s.P = P;
        s.samples += 1;
      } else {
        payload_estimate_reset(p, s);
      }
    }
  }
  PayloadEstimate e;
  e.mass = std::fmin(std::fmax(s.theta[0], real(0)), p.payload_max);
  if (!std::isfinite(e.mass)) e.mass = 0;
  const real m_c = real(5e-3);  // below 5 g the offset is not resolved
  if (e.mass > m_c) {
    Vec3 c(s.theta[1] / e.mass, s.theta[2] / e.mass, 0);
    const real n = c.norm();
    if (n > p.payload_offset_max) c *= p.payload_offset_max / n;
    if (all_finite(c)) e.offset_D = c;
  }
  return e;
}

real payload_load_update(const ArmFeedforwardParams& p, PayloadLoadState& s, const Vec3& tau_load,
                         const Vec3& tau_arm, const Vec3& s_reg, bool slow, real dt) {
  const bool finite = all_finite(tau_load, tau_arm, s_reg, dt) && dt > 0;
  if (finite && slow) {
    const real y = s_reg.dot(tau_load - tau_arm), h = s_reg.squaredNorm();
    if (s.samples == 0) {
      s.num = y;
      s.den = h;
    } else {
      const real a = real(1) - std::exp(-dt / p.payload_tau);
      s.num += a * (y - s.num);
      s.den += a * (h - s.den);
    }
    s.samples += 1;
    if (!std::isfinite(s.num) || !std::isfinite(s.den)) {
      s = PayloadLoadState{};  // readings beyond any torque overflowed the sums: start again
    } else if (s.den > 0) {
      s.mass = std::fmin(std::fmax(s.num / s.den, real(0)), p.payload_max);
    }
  }
  if (!std::isfinite(s.mass)) s = PayloadLoadState{};
  return s.mass;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
