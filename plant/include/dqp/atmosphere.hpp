// Atmosphere: ISA troposphere (ICAO Doc 7488 / ISO 2533) with a temperature
// offset: T = T0 - L h + dT, p = p0 (1 - L h / T0)^(g0 / (R L)), rho = p / (R T),
// h = field elevation + height above the field [m].
#pragma once

#include <cmath>

namespace dqp {

struct AtmosphereParams {
  double field_elevation = 222.0;  // [m above MSL]
  double temperature_offset = 0.0;  // deviation from ISA [K]
};

constexpr double kIsaT0 = 288.15, kIsaP0 = 101325.0, kIsaLapse = 0.0065, kIsaR = 287.05287, kIsaG0 = 9.80665;

inline double isa_temperature(const AtmosphereParams& a, double height) {
  return kIsaT0 - kIsaLapse * (a.field_elevation + height) + a.temperature_offset;
}
inline double isa_pressure(const AtmosphereParams& a, double height) {
  const double h = a.field_elevation + height;
  return kIsaP0 * std::pow(1.0 - kIsaLapse * h / kIsaT0, kIsaG0 / (kIsaR * kIsaLapse));
}
inline double isa_density(const AtmosphereParams& a, double height) {
  return isa_pressure(a, height) / (kIsaR * isa_temperature(a, height));
}

}  // namespace dqp
