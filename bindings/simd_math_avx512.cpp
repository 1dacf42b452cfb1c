// SLEEF kernels for AVX-512 (this file alone is compiled with -mavx512f).
#include "simd_math_detail.hpp"

#if defined(DQ_HAVE_SLEEF) && defined(__AVX512F__)
#include <immintrin.h>
#include <sleef.h>

#include "simd_math_loops.hpp"

namespace dqb::detail {

namespace {
struct Avx512 {
  static constexpr std::size_t width = 8;
  static __m512d load(const double* p) { return _mm512_loadu_pd(p); }
  static void store(double* p, __m512d v) { _mm512_storeu_pd(p, v); }
  static __m512d atan(__m512d v) { return Sleef_atand8_u10avx512f(v); }
  static void sincos(__m512d v, double* s, double* c) {
    const Sleef___m512d_2 r = Sleef_sincosd8_u10avx512f(v);
    _mm512_storeu_pd(s, r.x);
    _mm512_storeu_pd(c, r.y);
  }
};
}  // namespace

// vzeroupper on the way out: the callers' scalar code is legacy SSE and pays a
// merge penalty on every instruction while the upper register halves are dirty
// (measured: batch IK 26 -> 98 ns per point when the compiler, at -Os, left
// the instruction out).
void atan_avx512(double* x, std::size_t n) {
  atan_loop<Avx512>(x, n);
  _mm256_zeroupper();
}
void sincos_avx512(const double* x, double* s, double* c, std::size_t n) {
  sincos_loop<Avx512>(x, s, c, n);
  _mm256_zeroupper();
}

}  // namespace dqb::detail
#endif
