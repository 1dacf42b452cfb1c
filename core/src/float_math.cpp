// The float kernels of dq/float_math.hpp. Polynomials in Horner form, no fused
// multiply-add assumed (the firmware builds with -ffp-contract=off, as x86 without FMA).
#include "dq/float_math.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {
namespace fm {

namespace {
// pi/2 split for Cody-Waite reduction: kP1 has 8 significant bits and kP2 11, so k kP1
// and k kP2 are exact for |k| < 2^13 (|x| <= 8192)
constexpr float kReduceMax = 8192.0f;
constexpr float kNoReduce = 0.78f;
constexpr float kTwoOverPi = 6.366197466850281e-01f;
constexpr float kP1 = 1.5703125f;
constexpr float kP2 = 4.837512969970703e-04f;
constexpr float kP3 = 7.549790126404332e-08f;
// sin r = r + r^3 (S1 + S2 r^2 + S3 r^4), cos r = 1 - r^2/2 + r^4 (C1 + C2 r^2 + C3 r^4)
// on |r| <= pi/4 (minimax; with the coefficients in float: relative 7.9e-9, absolute 5.1e-10)
constexpr float kS1 = -1.666665524e-01f, kS2 = 8.332161233e-03f, kS3 = -1.951528684e-04f;
constexpr float kC1 = 4.166664556e-02f, kC2 = -1.388736768e-03f, kC3 = 2.443845187e-05f;
// atan t = t + t^3 P(t^2) on [0, 1], P of degree 8 (minimax; in float: relative 2.1e-8)
constexpr float kA[9] = {-3.333329856e-01f, 1.999854892e-01f,  -1.426424086e-01f,
                         1.095218360e-01f,  -8.403442800e-02f, 5.795744807e-02f,
                         -3.117769025e-02f, 1.091451570e-02f,  -1.793600153e-03f};
// pi/2 and pi as float plus their remainders
constexpr float kPiO2 = 1.5707963705062866f, kPiO2Lo = -4.371139006309477e-08f;
constexpr float kPi_ = 3.1415927410125732f, kPiLo = -8.742278012618954e-08f;

// the library's for large, infinite or NaN arguments (out of line: the fast path saves
// no registers for it)
__attribute__((noinline)) void sincos_libm(float x, float& s, float& c) {
  s = std::sin(x);
  c = std::cos(x);
}

// atan of t in [0, 1]
inline float atan01(float t) {
  const float z = t * t;
  float p = kA[8];
  for (int k = 7; k >= 0; --k) p = kA[k] + z * p;
  return t + t * z * p;
}

// sin r and cos r on |r| <= pi/4
inline void sincos_poly(float r, float& s, float& c) {
  const float z = r * r;
  s = r + r * z * (kS1 + z * (kS2 + z * kS3));
  c = (1.0f - 0.5f * z) + z * z * (kC1 + z * (kC2 + z * kC3));
}
}  // namespace

void sincos(float x, float& s, float& c) {
  const float ax = std::fabs(x);
  // |x| < 0.78: the nearest quadrant is 0 (|x 2/pi| < 0.4966, so k = 0 below) and the
  // reduction gives r = x exactly: the same values without it (attitude angles, joints)
  if (ax < kNoReduce) return sincos_poly(x, s, c);
  if (!(ax <= kReduceMax)) return sincos_libm(x, s, c);  // large, infinite or NaN
  const float q = x * kTwoOverPi;
  const int k = static_cast<int>(q + (q >= 0 ? 0.5f : -0.5f));  // nearest quadrant
  const float fk = static_cast<float>(k);
  const float r = ((x - fk * kP1) - fk * kP2) - fk * kP3;
  float sr, cr;
  sincos_poly(r, sr, cr);
  switch (k & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

float atan(float x) {
  const float a = std::fabs(x);
  // atan a = pi/2 - atan(1/a) beyond 1 (NaN stays NaN, infinity gives pi/2)
  const float r = a > 1.0f ? (kPiO2 - atan01(1.0f / a)) + kPiO2Lo : atan01(a);
  return std::copysign(r, x);
}

float atan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  if (!(ax <= 3.4e38f && ay <= 3.4e38f) || (ax == 0 && ay == 0)) return std::atan2(y, x);  // IEEE special cases
  float r = ay <= ax ? atan01(ay / ax) : (kPiO2 - atan01(ax / ay)) + kPiO2Lo;
  if (std::signbit(x)) r = (kPi_ - r) + kPiLo;
  return std::copysign(r, y);
}

float asin(float x) {
  if (!(std::fabs(x) <= 1.0f)) return std::asin(x);  // NaN
  // asin x = atan2(x, sqrt(1 - x^2)); (1 - x)(1 + x) keeps 1 - x^2 exact near |x| = 1
  return fm::atan2(x, std::sqrt((1.0f - x) * (1.0f + x)));
}

}  // namespace fm
}  // namespace DQ_PRECISION_NS
}  // namespace dq
