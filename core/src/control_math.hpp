// Private helpers of the control blocks' init-time design (double precision,
// fixed size, no heap): matrix exponential, characteristic polynomial,
// polynomial products, Routh-Hurwitz test. Used only at init, so the float
// build runs them in double too.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>

namespace dq {
namespace cm {

using Poly = std::array<double, 12>;  // ascending powers, c[0] + c[1] s + ...

inline Poly poly_zero() {
  Poly p;
  p.fill(0.0);
  return p;
}
inline int poly_degree(const Poly& p, double tol = 0) {
  for (int k = int(p.size()) - 1; k >= 0; --k)
    if (std::abs(p[k]) > tol) return k;
  return -1;
}
inline Poly poly_mul(const Poly& a, const Poly& b) {
  Poly c = poly_zero();
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; i + j < c.size(); ++j) c[i + j] += a[i] * b[j];
  return c;
}
inline Poly poly_linear(double a0) {  // s + a0
  Poly p = poly_zero();
  p[0] = a0;
  p[1] = 1;
  return p;
}

// e^{M} by scaling and squaring with a degree-16 Taylor series.
template <int N>
Eigen::Matrix<double, N, N> expm(const Eigen::Matrix<double, N, N>& M) {
  using Mat = Eigen::Matrix<double, N, N>;
  const double nrm = M.cwiseAbs().rowwise().sum().maxCoeff();
  int sq = 0;
  double scale = 1;
  while (nrm * scale > 0.25) {
    scale *= 0.5;
    ++sq;
  }
  const Mat A = M * scale;
  Mat E = Mat::Identity(), term = Mat::Identity();
  for (int k = 1; k <= 16; ++k) {
    term = term * A / double(k);
    E += term;
  }
  for (int i = 0; i < sq; ++i) E = E * E;
  return E;
}

// det(sI - A) by Faddeev-LeVerrier.
template <int N>
Poly charpoly(const Eigen::Matrix<double, N, N>& A) {
  using Mat = Eigen::Matrix<double, N, N>;
  Poly c = poly_zero();
  c[N] = 1;
  Mat Mk = Mat::Zero();
  for (int k = 1; k <= N; ++k) {
    Mk = A * Mk + c[N - k + 1] * Mat::Identity();
    c[N - k] = -(A * Mk).trace() / double(k);
  }
  return c;
}

// ZOH discretisation of (A, B) over T: [[A, B], [0, 0]] T exponentiated.
template <int N, int M>
void zoh(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, M>& B, double T,
         Eigen::Matrix<double, N, N>& Ad, Eigen::Matrix<double, N, M>& Bd) {
  Eigen::Matrix<double, N + M, N + M> Z = Eigen::Matrix<double, N + M, N + M>::Zero();
  Z.template topLeftCorner<N, N>() = A * T;
  Z.template topRightCorner<N, M>() = B * T;
  const Eigen::Matrix<double, N + M, N + M> E = expm<N + M>(Z);
  Ad = E.template topLeftCorner<N, N>();
  Bd = E.template topRightCorner<N, M>();
}

// Routh-Hurwitz: all roots of p (degree n, p[n] != 0) in the open left half-plane.
inline bool hurwitz(const Poly& p, int n) {
  if (n < 1 || p[n] == 0) return false;
  double a[14] = {}, b[14] = {};
  for (int k = 0; 2 * k <= n; ++k) a[k] = p[n - 2 * k] / p[n];
  for (int k = 0; 2 * k + 1 <= n; ++k) b[k] = p[n - 1 - 2 * k] / p[n];
  if (!(a[0] > 0)) return false;
  for (int r = 1; r <= n; ++r) {
    if (!(b[0] > 0)) return false;
    double next[14] = {};
    for (int k = 0; k < 13; ++k) next[k] = a[k + 1] - a[0] * b[k + 1] / b[0];
    for (int k = 0; k < 14; ++k) {
      a[k] = b[k];
      b[k] = next[k];
    }
  }
  return true;
}

}  // namespace cm
}  // namespace dq
