// Wind: steady mean plus Dryden turbulence (MIL-F-8785C, MIL-HDBK-1797 form
// filters), frozen-turbulence time scale L/V with V the mean wind speed (not
// less than airspeed_floor, since a hovering vehicle sees the wind sweep past).
// One-sided PSDs over angular frequency w [rad/s], each integrating to sigma^2:
//   Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)
//   Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2  (same for w)
// realised by  H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s),
//              H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) T_v s) / (1 + T_v s)^2,  T = L / V,
// discretised with the bilinear transform and driven by white noise of
// variance pi / dt (one-sided PSD 1 up to the Nyquist frequency).
// Axes: u along the horizontal mean wind (world x if calm), v = z x u, w = z up.
#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "dqp/rng.hpp"

namespace dqp {

struct WindParams {
  double mean[3] = {0, 0, 0};           // steady wind in W [m/s]
  double sigma[3] = {0, 0, 0};          // turbulence intensities u, v, w [m/s]
  double length_scale[3] = {5, 5, 1};   // Dryden scale lengths L_u, L_v, L_w [m]
  double airspeed_floor = 1.0;          // smallest V in T = L / V [m/s]
};

// Second-order section y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x
struct Biquad {
  double b0 = 0, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  double z1 = 0, z2 = 0;  // transposed direct form II state
  double step(double x) {
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
};

// Bilinear transform s = (2/dt)(1 - z^-1)/(1 + z^-1) of
// H(s) = (n0 + n1 s + n2 s^2) / (d0 + d1 s + d2 s^2).
inline Biquad bilinear(double n0, double n1, double n2, double d0, double d1, double d2, double dt) {
  const double c = 2.0 / dt, c2 = c * c;
  const double B0 = n0 + n1 * c + n2 * c2, B1 = 2 * n0 - 2 * n2 * c2, B2 = n0 - n1 * c + n2 * c2;
  const double A0 = d0 + d1 * c + d2 * c2, A1 = 2 * d0 - 2 * d2 * c2, A2 = d0 - d1 * c + d2 * c2;
  Biquad f;
  f.b0 = B0 / A0; f.b1 = B1 / A0; f.b2 = B2 / A0; f.a1 = A1 / A0; f.a2 = A2 / A0;
  return f;
}

struct WindState {
  Biquad filt[3];
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX(), axis_v = Eigen::Vector3d::UnitY(),
                  axis_w = Eigen::Vector3d::UnitZ();
  double noise_std = 0;
  Rng rng;
  Eigen::Vector3d wind_W = Eigen::Vector3d::Zero();  // current wind [m/s]
};

inline double wind_speed_scale(const WindParams& p) {
  const double v = std::sqrt(p.mean[0] * p.mean[0] + p.mean[1] * p.mean[1] + p.mean[2] * p.mean[2]);
  return std::max(v, p.airspeed_floor);
}

inline void wind_reset(const WindParams& p, WindState& s, double dt, std::uint64_t seed) {
  s = WindState{};
  s.rng.seed(seed, kStreamWind);
  const double V = wind_speed_scale(p);
  const double kPi = 3.141592653589793;
  for (int k = 0; k < 3; ++k) {
    const double L = p.length_scale[k], T = L / V, sg = p.sigma[k];
    if (k == 0) {
      const double K = sg * std::sqrt(2.0 * L / (kPi * V));
      s.filt[k] = bilinear(K, 0, 0, 1, T, 0, dt);
    } else {
      const double K = sg * std::sqrt(L / (kPi * V));
      s.filt[k] = bilinear(K, K * std::sqrt(3.0) * T, 0, 1, 2 * T, T * T, dt);
    }
  }
  s.noise_std = std::sqrt(kPi / dt);
  const double h = std::hypot(p.mean[0], p.mean[1]);
  if (h > 1e-9) s.axis_u = {p.mean[0] / h, p.mean[1] / h, 0};
  s.axis_v = s.axis_w.cross(s.axis_u);
  s.wind_W = Eigen::Vector3d(p.mean);
}

// Advance one sample: returns the wind in W [m/s].
inline Eigen::Vector3d wind_step(const WindParams& p, WindState& s) {
  const double u = s.filt[0].step(s.noise_std * s.rng.normal());
  const double v = s.filt[1].step(s.noise_std * s.rng.normal());
  const double w = s.filt[2].step(s.noise_std * s.rng.normal());
  s.wind_W = Eigen::Vector3d(p.mean) + u * s.axis_u + v * s.axis_v + w * s.axis_w;
  return s.wind_W;
}

}  // namespace dqp
