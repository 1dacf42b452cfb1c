// Single-precision sine/cosine, arctangent and arcsine for the flight step on the
// Cortex-M4F: range reduction and minimax polynomials (coefficients derived by
// firmware/tools/minimax.py), no tables: on the M4 48 cycles for a sine and cosine pair
// below |x| = 0.78 (no reduction there), about 70 above, and 57 for an arctangent, where
// newlib's sinf and cosf take about 120 together at the step's arguments (more for large
// ones) and its atanf 120 (docs/firmware.md).
//
// Accuracy, against the host's double-precision libm (tests/cpp/test_float_math.cpp
// asserts these bounds):
//   fm::sincos  |x| <= 8192: absolute error <= 1.2e-7, within 2 float ulps for
//               |x| <= pi; beyond 8192, infinities and NaN: std::sin / std::cos
//   fm::atan    every float: within 2 ulps
//   fm::atan2   finite (y, x) not both zero: within 2 ulps (tested for |x|, |y| in
//               [2^-20, 2^21)); other cases std::atan2
//   fm::asin    [-1, 1]: within 2.5 ulps, absolute <= 2.4e-7; outside: std::asin (NaN)
//
// dq::sin_cos, dq::atan_r, dq::atan2_r, dq::asin_r are the core's entry points: these kernels
// in the float build, the standard library's functions in the double build. The flight step
// calls the first three (the position loop's roll is an arctangent: docs/firmware.md).
#pragma once

#include <cmath>

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {
namespace fm {

void sincos(float x, float& s, float& c);
float atan(float x);
float atan2(float y, float x);
float asin(float x);

}  // namespace fm

#if defined(DQ_REAL_FLOAT)
inline void sin_cos(real x, real& s, real& c) { fm::sincos(x, s, c); }
inline real atan_r(real x) { return fm::atan(x); }
inline real atan2_r(real y, real x) { return fm::atan2(y, x); }
inline real asin_r(real x) { return fm::asin(x); }
#else
inline void sin_cos(real x, real& s, real& c) {
  s = std::sin(x);
  c = std::cos(x);
}
inline real atan_r(real x) { return std::atan(x); }
inline real atan2_r(real y, real x) { return std::atan2(y, x); }
inline real asin_r(real x) { return std::asin(x); }
#endif

}  // namespace DQ_PRECISION_NS
}  // namespace dq
