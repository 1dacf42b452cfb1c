// IMU: gyroscope and accelerometer, each axis
//   y = sat(quant(x + b + n)),  n ~ N(0, N_d^2 / dt_s)  (white, noise density N_d),
//   b_{k+1} = b_k + K sqrt(dt_s) w_k  (bias random walk K),  b_0 ~ N(0, sigma_b0^2),
// sampled at its own period dt_s. Allan deviation of the white part: N_d / sqrt(tau)
// (IEEE Std 952), so at tau = 1 s it equals the noise density.
// The gyro measures the airframe's angular velocity in B, the accelerometer the
// specific force a - g at the IMU site in B.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "dqp/rng.hpp"

namespace dqp {

struct InertialAxisParams {
  double noise_density = 0;     // [unit / sqrt(Hz)]
  double bias_random_walk = 0;  // [unit / s / sqrt(Hz)] = [unit / sqrt(s)]
  double bias_initial = 0;      // 1-sigma turn-on bias [unit]
  double quantum = 0;           // LSB [unit]; 0 = no quantisation
  double range = 1e9;           // full scale, +-[unit]
};

struct ImuParams {
  InertialAxisParams gyro;   // unit rad/s
  InertialAxisParams accel;  // unit m/s^2
  double rate_hz = 1000.0;
};

struct ImuState {
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(), accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), accel = Eigen::Vector3d::Zero();  // last outputs
  Rng rng_gyro, rng_accel;
};

inline void imu_reset(const ImuParams& p, ImuState& s, std::uint64_t seed) {
  s = ImuState{};
  s.rng_gyro.seed(seed, kStreamGyro);
  s.rng_accel.seed(seed, kStreamAccel);
  for (int k = 0; k < 3; ++k) {
    s.gyro_bias[k] = p.gyro.bias_initial * s.rng_gyro.normal();
    s.accel_bias[k] = p.accel.bias_initial * s.rng_accel.normal();
  }
}

inline double inertial_axis(const InertialAxisParams& p, double truth, double& bias, Rng& rng, double dt) {
  bias += p.bias_random_walk * std::sqrt(dt) * rng.normal();
  double y = truth + bias + p.noise_density / std::sqrt(dt) * rng.normal();
  if (p.quantum > 0) y = std::nearbyint(y / p.quantum) * p.quantum;
  return std::min(p.range, std::max(-p.range, y));
}

// One sample from the truth: omega_B [rad/s], specific force f_B [m/s^2].
inline void imu_sample(const ImuParams& p, ImuState& s, const Eigen::Vector3d& omega_B, const Eigen::Vector3d& f_B) {
  const double dt = 1.0 / p.rate_hz;
  for (int k = 0; k < 3; ++k) {
    s.gyro[k] = inertial_axis(p.gyro, omega_B[k], s.gyro_bias[k], s.rng_gyro, dt);
    s.accel[k] = inertial_axis(p.accel, f_B[k], s.accel_bias[k], s.rng_accel, dt);
  }
}

}  // namespace dqp
