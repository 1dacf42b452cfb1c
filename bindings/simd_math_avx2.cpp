// SLEEF kernels for AVX2 + FMA (this file alone is compiled with -mavx2 -mfma).
#include "simd_math_detail.hpp"

#if defined(DQ_HAVE_SLEEF) && defined(__AVX2__)
#include <immintrin.h>
#include <sleef.h>

#include "simd_math_loops.hpp"

namespace dqb::detail {

namespace {
struct Avx2 {
  static constexpr std::size_t width = 4;
  static __m256d load(const double* p) { return _mm256_loadu_pd(p); }
  static void store(double* p, __m256d v) { _mm256_storeu_pd(p, v); }
  static __m256d atan(__m256d v) { return Sleef_atand4_u10avx2(v); }
  static void sincos(__m256d v, double* s, double* c) {
    const Sleef___m256d_2 r = Sleef_sincosd4_u10avx2(v);
    _mm256_storeu_pd(s, r.x);
    _mm256_storeu_pd(c, r.y);
  }
};
}  // namespace

// vzeroupper on the way out: the callers' scalar code is legacy SSE and pays a
// merge penalty on every instruction while the upper register halves are dirty
// (measured: batch IK 26 -> 98 ns per point when the compiler, at -Os, left
// the instruction out).
void atan_avx2(double* x, std::size_t n) {
  atan_loop<Avx2>(x, n);
  _mm256_zeroupper();
}
void sincos_avx2(const double* x, double* s, double* c, std::size_t n) {
  sincos_loop<Avx2>(x, s, c, n);
  _mm256_zeroupper();
}

}  // namespace dqb::detail
#endif
