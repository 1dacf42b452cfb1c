// Finiteness checks without a branch per value (private to core/src): x - x is 0 for a finite
// x and NaN for an infinite or NaN one, so a sum of such terms is 0 exactly when every value
// is finite: one compare for a group of scalars, vectors and matrices.
#pragma once

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

inline real nonfinite_sum(real x) { return x - x; }
template <int R, int C>
inline real nonfinite_sum(const Eigen::Matrix<real, R, C>& m) {
  real s = m.data()[0] - m.data()[0];
  for (int i = 1; i < R * C; ++i) s += m.data()[i] - m.data()[i];
  return s;
}
// Whether every value (scalars, fixed-size vectors and matrices) is finite.
template <class... T>
inline bool all_finite(const T&... v) {
  return (nonfinite_sum(v) + ...) == 0;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
