// State estimator: complementary filter. Between motion-capture fixes it
// integrates the IMU (strapdown, eq.: q <- q exp((w_gyro - b_g) dt),
// a_W = R f_B + g_W, p <- p + v dt + a dt^2/2, v <- v + a dt); each delayed
// motion-capture fix is compared with the estimate at the time the fix was true
// (a short history) and the innovation corrects the present state:
//   p += k_p T e_p,  v += k_v T e_p,  q <- q exp(k_q T e_q),  b_g -= k_b T e_q,
// T the mocap period, e_q the attitude innovation as a rotation vector in B.
#pragma once

#include <Eigen/Geometry>

#include "dqp/mocap.hpp"
#include "dqp/rotation_vector.hpp"

namespace dqp {

struct EstimatorParams {
  double k_p = 24.0;    // position innovation gain [1/s]
  double k_v = 225.0;   // velocity from position innovation [1/s^2]
  double k_q = 5.0;     // attitude innovation gain [1/s]
  double k_b = 0.5;     // gyro-bias gain [1/s^2]
};

constexpr int kEstHistory = 256;

struct EstimatorState {
  Eigen::Vector3d pos_W = Eigen::Vector3d::Zero(), vel_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_B = Eigen::Vector3d::Zero(), omega_B = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  double t = 0;
  // history of (t, p, q) at IMU ticks for delayed fixes
  double hist_t[kEstHistory];
  Eigen::Vector3d hist_p[kEstHistory];
  Eigen::Quaterniond hist_q[kEstHistory];
  int hist_head = 0, hist_size = 0;
};

inline void estimator_reset(EstimatorState& s, double t, const Eigen::Vector3d& pos_W, const Eigen::Vector3d& vel_W,
                            const Eigen::Quaterniond& q_WB) {
  s = EstimatorState{};
  s.t = t;
  s.pos_W = pos_W;
  s.vel_W = vel_W;
  s.q_WB = q_WB;
}

inline void estimator_predict(EstimatorState& s, double t, const Eigen::Vector3d& gyro_B, const Eigen::Vector3d& accel_B,
                              const Eigen::Vector3d& gravity_W, double dt) {
  s.omega_B = gyro_B - s.gyro_bias_B;
  s.q_WB = (s.q_WB * quat_from_rotation_vector(dt * s.omega_B)).normalized();
  const Eigen::Vector3d a_W = s.q_WB * accel_B + gravity_W;
  s.pos_W = s.pos_W + dt * s.vel_W + (0.5 * dt * dt) * a_W;
  s.vel_W = s.vel_W + dt * a_W;
  s.t = t;
  const int i = (s.hist_head + s.hist_size) % kEstHistory;
  s.hist_t[i] = t;
  s.hist_p[i] = s.pos_W;
  s.hist_q[i] = s.q_WB;
  if (s.hist_size < kEstHistory) ++s.hist_size; else s.hist_head = (s.hist_head + 1) % kEstHistory;
}

inline void estimator_correct(const EstimatorParams& p, EstimatorState& s, const MocapSample& m, double T) {
  // the newest stored estimate not later than the fix
  Eigen::Vector3d p_then = s.pos_W;
  Eigen::Quaterniond q_then = s.q_WB;
  for (int n = s.hist_size - 1; n >= 0; --n) {
    const int i = (s.hist_head + n) % kEstHistory;
    if (s.hist_t[i] <= m.t_meas + 1e-9) {
      p_then = s.hist_p[i];
      q_then = s.hist_q[i];
      break;
    }
  }
  const Eigen::Vector3d e_p = m.pos_W - p_then;
  const Eigen::Vector3d e_q = rotation_vector_from_quat(q_then.conjugate() * m.q_WB);
  s.pos_W = s.pos_W + (p.k_p * T) * e_p;
  s.vel_W = s.vel_W + (p.k_v * T) * e_p;
  s.q_WB = (s.q_WB * quat_from_rotation_vector((p.k_q * T) * e_q)).normalized();
  s.gyro_bias_B = s.gyro_bias_B - (p.k_b * T) * e_q;
}

}  // namespace dqp
