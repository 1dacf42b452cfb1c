// Vectorised elementwise math for the core's batch functions (host only):
// SLEEF's 1-ulp atan and sincos on AVX-512 or AVX2 when the CPU has them,
// chosen once at run time; nullptr (plain std:: loops) otherwise.
#pragma once

#include "dq/delta_kinematics.hpp"
#include "simd_math_detail.hpp"

namespace dqb {

const dq::DeltaMathKernels* simd_kernels();
// Name of the kernel set in use: "sleef-avx512", "sleef-avx2" or "std"
// (DQ_SIMD=std in the environment forces the plain std:: loops).
const char* simd_kernels_name();


}  // namespace dqb
