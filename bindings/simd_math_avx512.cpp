// SLEEF kernels for AVX-512 (this file alone is compiled with -mavx512f).
#include "simd_math_detail.hpp"

#if defined(DQ_HAVE_SLEEF) && defined(__AVX512F__)
#include <immintrin.h>
#include <sleef.h>

namespace dqb::detail {

// The tail goes through the same vector kernel (zero-padded), so a value gets
// bit-identical results whether it comes alone or inside a batch.
void atan_avx512(double* x, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(x + i, Sleef_atand8_u10avx512f(_mm512_loadu_pd(x + i)));
  if (i < n) {
    alignas(64) double buf[8] = {};
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    _mm512_storeu_pd(buf, Sleef_atand8_u10avx512f(_mm512_loadu_pd(buf)));
    for (std::size_t k = i; k < n; ++k) x[k] = buf[k - i];
  }
}

void sincos_avx512(const double* x, double* s, double* c, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const Sleef___m512d_2 r = Sleef_sincosd8_u10avx512f(_mm512_loadu_pd(x + i));
    _mm512_storeu_pd(s + i, r.x);
    _mm512_storeu_pd(c + i, r.y);
  }
  if (i < n) {
    alignas(64) double buf[8] = {};
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    const Sleef___m512d_2 r = Sleef_sincosd8_u10avx512f(_mm512_loadu_pd(buf));
    alignas(64) double bs[8], bc[8];
    _mm512_storeu_pd(bs, r.x);
    _mm512_storeu_pd(bc, r.y);
    for (std::size_t k = i; k < n; ++k) {
      s[k] = bs[k - i];
      c[k] = bc[k - i];
    }
  }
}

}  // namespace dqb::detail
#endif
