// The SLEEF kernels' loop, written once for any vector width: full vectors
// straight from memory, the tail zero-padded through the same vector kernel
// so that a value gets bit-identical results alone or inside a batch.
// Included by simd_math_avx512.cpp and simd_math_avx2.cpp, each compiled with
// its own ISA flags; Traits supplies the vector type and the intrinsics.
#pragma once

#include <cstddef>

namespace dqb::detail {

template <class T>
void atan_loop(double* x, std::size_t n) {
  constexpr std::size_t W = T::width;
  std::size_t i = 0;
  for (; i + W <= n; i += W) T::store(x + i, T::atan(T::load(x + i)));
  if (i < n) {
    alignas(64) double buf[W] = {};
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    T::store(buf, T::atan(T::load(buf)));
    for (std::size_t k = i; k < n; ++k) x[k] = buf[k - i];
  }
}

template <class T>
void sincos_loop(const double* x, double* s, double* c, std::size_t n) {
  constexpr std::size_t W = T::width;
  std::size_t i = 0;
  for (; i + W <= n; i += W) T::sincos(T::load(x + i), s + i, c + i);
  if (i < n) {
    alignas(64) double buf[W] = {}, bs[W], bc[W];
    for (std::size_t k = i; k < n; ++k) buf[k - i] = x[k];
    T::sincos(T::load(buf), bs, bc);
    for (std::size_t k = i; k < n; ++k) {
      s[k] = bs[k - i];
      c[k] = bc[k - i];
    }
  }
}

}  // namespace dqb::detail
