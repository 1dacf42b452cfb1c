// The float kernels of dq/float_math.hpp (the flight step's sine/cosine, arctangent and
// arcsine in the float build) against the host's double-precision libm: the accuracy the
// header states, over the whole argument range (dense where the polynomials work, the
// library's own results where they hand over), and the IEEE special cases.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "dq/float_math.hpp"

using namespace dq;

namespace {
const float kInf = std::numeric_limits<float>::infinity();
const float kNaN = std::numeric_limits<float>::quiet_NaN();

// The spacing of floats at the float nearest to r (the unit of the error in ulps).
double ulp_at(double r) {
  const float f = std::fabs(float(r));
  return f == 0 ? std::ldexp(1.0, -149) : double(std::nextafter(f, kInf) - f);
}
float from_bits(std::uint32_t b) {
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}
}  // namespace

TEST(FloatMath, SinCosWithinTheStatedErrorOverTheReducedRange) {
  double abs_s = 0, abs_c = 0, ulp_s = 0, ulp_c = 0;
  const long n = 4000000;
  for (long i = 0; i <= n; ++i) {
    const float x = -8192.0f + 16384.0f * float(i) / float(n);
    float s, c;
    fm::sincos(x, s, c);
    const double rs = std::sin(double(x)), rc = std::cos(double(x));
    abs_s = std::fmax(abs_s, std::fabs(double(s) - rs));
    abs_c = std::fmax(abs_c, std::fabs(double(c) - rc));
  }
  for (long i = 0; i <= n; ++i) {  // |x| <= pi, where the ulp bound holds
    const float x = -3.14159274f + 6.28318548f * float(i) / float(n);
    float s, c;
    fm::sincos(x, s, c);
    const double rs = std::sin(double(x)), rc = std::cos(double(x));
    ulp_s = std::fmax(ulp_s, std::fabs(double(s) - rs) / ulp_at(rs));
    ulp_c = std::fmax(ulp_c, std::fabs(double(c) - rc) / ulp_at(rc));
  }
  EXPECT_LE(abs_s, 1.2e-7);
  EXPECT_LE(abs_c, 1.2e-7);
  EXPECT_LE(ulp_s, 2.0);
  EXPECT_LE(ulp_c, 2.0);
  // the quadrant boundaries and the reduction's limit
  for (float x : {0.0f, -0.0f, 0.785398185f, 1.57079637f, 3.14159274f, -1.57079637f, 4.71238899f, 8192.0f, -8192.0f}) {
    float s, c;
    fm::sincos(x, s, c);
    EXPECT_NEAR(s, std::sin(double(x)), 1.2e-7) << x;
    EXPECT_NEAR(c, std::cos(double(x)), 1.2e-7) << x;
  }
}

TEST(FloatMath, SinCosHandsLargeAndSpecialArgumentsToTheLibrary) {
  for (std::uint32_t b = 0x46000001u; b < 0x7f800000u; b += 9973) {  // 8192 < |x| < inf
    for (float x : {from_bits(b), -from_bits(b)}) {
      float s, c;
      fm::sincos(x, s, c);
      EXPECT_EQ(s, std::sin(x));
      EXPECT_EQ(c, std::cos(x));
    }
  }
  for (float x : {kInf, -kInf, kNaN}) {
    float s, c;
    fm::sincos(x, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << x;
  }
}

TEST(FloatMath, AtanWithinTwoUlpsForEveryFloat) {
  double worst = 0;
  for (std::uint32_t b = 0; b < 0x7f800000u; b += 101) {  // every exponent, both signs
    for (float x : {from_bits(b), -from_bits(b)}) {
      const double r = std::atan(double(x));
      worst = std::fmax(worst, std::fabs(double(fm::atan(x)) - r) / ulp_at(r));
    }
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(fm::atan(kInf), float(kPi / 2));
  EXPECT_EQ(fm::atan(-kInf), -float(kPi / 2));
  EXPECT_TRUE(std::isnan(fm::atan(kNaN)));
  EXPECT_TRUE(std::signbit(fm::atan(-0.0f)));
}

TEST(FloatMath, Atan2WithinTwoUlpsInEveryQuadrant) {
  double worst = 0;
  // magnitudes from 2^-20 to 2^20, both signs: every quadrant and ratio
  for (int i = 0; i < 2000; ++i) {
    for (int j = 0; j < 2000; ++j) {
      const float y = std::ldexp(1.0f + float(i % 50) / 50.0f, i / 50 - 20) * (i % 2 ? -1.0f : 1.0f);
      const float x = std::ldexp(1.0f + float(j % 50) / 50.0f, j / 50 - 20) * (j % 2 ? -1.0f : 1.0f);
      const double r = std::atan2(double(y), double(x));
      worst = std::fmax(worst, std::fabs(double(fm::atan2(y, x)) - r) / ulp_at(r));
    }
  }
  EXPECT_LE(worst, 2.0);
  // the IEEE cases are the library's
  for (float y : {0.0f, -0.0f, 1.0f, -1.0f, kInf, -kInf})
    for (float x : {0.0f, -0.0f, 1.0f, -1.0f, kInf, -kInf}) {
      if (std::isfinite(x) && std::isfinite(y) && !(x == 0 && y == 0)) continue;
      const float got = fm::atan2(y, x), want = std::atan2(y, x);
      EXPECT_TRUE(got == want && std::signbit(got) == std::signbit(want)) << y << " " << x;
    }
  EXPECT_TRUE(std::isnan(fm::atan2(kNaN, 1.0f)));
  EXPECT_TRUE(std::isnan(fm::atan2(1.0f, kNaN)));
}

TEST(FloatMath, AsinWithinTheStatedErrorOnItsDomain) {
  double worst_ulp = 0, worst_abs = 0;
  const long n = 4000000;
  for (long i = 0; i <= n; ++i) {
    const float x = -1.0f + 2.0f * float(i) / float(n);
    const double r = std::asin(double(x));
    const double e = std::fabs(double(fm::asin(x)) - r);
    worst_abs = std::fmax(worst_abs, e);
    if (r != 0) worst_ulp = std::fmax(worst_ulp, e / ulp_at(r));
  }
  EXPECT_LE(worst_abs, 2.4e-7);
  EXPECT_LE(worst_ulp, 2.5);
  EXPECT_EQ(fm::asin(1.0f), float(kPi / 2));
  EXPECT_EQ(fm::asin(-1.0f), -float(kPi / 2));
  EXPECT_TRUE(std::isnan(fm::asin(1.0000001f)));
  EXPECT_TRUE(std::isnan(fm::asin(kNaN)));
}

TEST(FloatMath, TheCoreCallsTheKernelsInFloatAndTheLibraryInDouble) {
  real s, c;
  sin_cos(real(0.7), s, c);
  if (sizeof(real) == 4) {
    float fs, fc;
    fm::sincos(0.7f, fs, fc);
    EXPECT_EQ(s, fs);
    EXPECT_EQ(c, fc);
    EXPECT_EQ(atan2_r(real(0.3), real(-2)), fm::atan2(0.3f, -2.0f));
  } else {
    EXPECT_EQ(s, std::sin(real(0.7)));
    EXPECT_EQ(c, std::cos(real(0.7)));
    EXPECT_EQ(asin_r(real(0.3)), std::asin(real(0.3)));
  }
}
