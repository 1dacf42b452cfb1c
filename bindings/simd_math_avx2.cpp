// SLEEF kernels for AVX2 + FMA (this file alone is compiled with -mavx2 -mfma).
#include "simd_math_detail.hpp"

#if defined(DQ_HAVE_SLEEF) && defined(__AVX2__)
#include <immintrin.h>
#include <sleef.h>

namespace dqb::detail {

// The tail goes through the same vector kernel (zero-padded), so a value gets
// bit-identical results whether it comes alone or inside a batch.
void atan_avx2(double* x, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(x + i, Sleef_atand4_u10avx2(_mm256_loadu_pd(x + i)));
  if (i < n) {
    alignas(64) double buf[4] = {};
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    _mm256_storeu_pd(buf, Sleef_atand4_u10avx2(_mm256_loadu_pd(buf)));
    for (std::size_t k = i; k < n; ++k) x[k] = buf[k - i];
  }
}

void sincos_avx2(const double* x, double* s, double* c, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const Sleef___m256d_2 r = Sleef_sincosd4_u10avx2(_mm256_loadu_pd(x + i));
    _mm256_storeu_pd(s + i, r.x);
    _mm256_storeu_pd(c + i, r.y);
  }
  if (i < n) {
    alignas(64) double buf[4] = {};
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    const Sleef___m256d_2 r = Sleef_sincosd4_u10avx2(_mm256_loadu_pd(buf));
    alignas(64) double bs[4], bc[4];
    _mm256_storeu_pd(bs, r.x);
    _mm256_storeu_pd(bc, r.y);
    for (std::size_t k = i; k < n; ++k) {
      s[k] = bs[k - i];
      c[k] = bc[k - i];
    }
  }
}

}  // namespace dqb::detail
#endif
