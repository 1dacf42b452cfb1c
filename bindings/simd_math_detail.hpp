// Declarations of the per-ISA kernels (no Eigen here: these files are
// compiled with ISA flags that Eigen's own configuration must not see).
#pragma once

#include <cstddef>

namespace dqb::detail {
void atan_avx512(double* x, std::size_t n);
void sincos_avx512(const double* x, double* s, double* c, std::size_t n);
void atan_avx2(double* x, std::size_t n);
void sincos_avx2(const double* x, double* s, double* c, std::size_t n);
}  // namespace dqb::detail
