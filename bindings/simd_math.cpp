// Run-time choice of the vectorised kernels (see simd_math.hpp).
#include "simd_math.hpp"

#include <cstdlib>
#include <string>

namespace dqb {

namespace {
struct Choice {
  const dq::DeltaMathKernels* kernels;
  const char* name;
};

Choice choose() {
  if (const char* env = std::getenv("DQ_SIMD"); env && std::string(env) == "std") return {nullptr, "std"};
#if defined(DQ_HAVE_SLEEF) && (defined(__x86_64__) || defined(__i386__))
  static const dq::DeltaMathKernels avx512{&detail::atan_avx512, &detail::sincos_avx512};
  static const dq::DeltaMathKernels avx2{&detail::atan_avx2, &detail::sincos_avx2};
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return {&avx512, "sleef-avx512"};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return {&avx2, "sleef-avx2"};
#endif
  return {nullptr, "std"};
}

const Choice& choice() {
  static const Choice c = choose();
  return c;
}
}  // namespace

const dq::DeltaMathKernels* simd_kernels() { return choice().kernels; }

const char* simd_kernels_name() { return choice().name; }

}  // namespace dqb
