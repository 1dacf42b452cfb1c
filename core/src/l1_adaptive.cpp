#include "dq/l1_adaptive.hpp"

#include <Eigen/LU>
#include <cmath>

#if !defined(DQ_NO_DOUBLE)
#include "control_math.hpp"
#endif

namespace dq {
inline namespace DQ_PRECISION_NS {

#if !defined(DQ_NO_DOUBLE)
namespace {
using M6 = Eigen::Matrix<double, 6, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;
using M65 = Eigen::Matrix<double, 6, 5>;
using cm::Poly;

// C_m adj(sI - A) b = det(sI - A + b C_m) - det(sI - A), C_m = e_phi.
Poly numerator(const M6& A, const V6& b, const Poly& delta) {
  M6 Ab = A;
  Ab.col(0) -= b;  // A - b C_m with C_m = [1 0 0 0 0 0]
  Poly n = cm::charpoly<6>(Ab);
  for (std::size_t k = 0; k < n.size(); ++k) n[k] -= delta[k];
  return n;
}

// Number of zeros at s = 0 (up to 2), judged on coefficients scaled by w0^k.
int origin_zeros(const Poly& n, double w0) {
  double big = 0;
  for (std::size_t k = 0; k < n.size(); ++k) big = std::max(big, std::abs(n[k]) * std::pow(w0, double(k)));
  if (big == 0) return 2;  // identically zero: nothing to invert
  int z = 0;
  while (z < 2 && std::abs(n[z]) * std::pow(w0, double(z)) < 1e-9 * big) ++z;
  return z;
}

Poly shift_down(const Poly& n, int k) {  // n / s^k (low coefficients ~0)
  Poly out = cm::poly_zero();
  for (std::size_t i = k; i < n.size(); ++i) out[i - k] = n[i];
  return out;
}
// A filter (F, G, H) in cascade form, given the eigenvalues z of F with their
// multiplicities: rows t_{N-1} = H, t_{k-1} = t_k (F - z_k I) of T give t_k F = z_k t_k +
// t_{k-1} with t_{-1} = H prod_k (F - z_k I) = 0 (Cayley-Hamilton), so T F = Fw T for Fw
// lower bidiagonal (z on the diagonal, ones below) and w = T x runs w+ = Fw w + T G u with
// y = H x = w_{N-1}: the same output for any input from rest. false when t_{-1} is not
// negligible (eigenvalues not those of F).
template <int N, int M>
bool to_cascade(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, M>& G,
                const Eigen::Matrix<double, N, 1>& H, const double (&z)[N], Eigen::Matrix<double, N, N>& Fw,
                Eigen::Matrix<double, N, M>& Gw) {
  using MN = Eigen::Matrix<double, N, N>;
  MN T;
  Eigen::Matrix<double, 1, N> t = H.transpose();
  double scale = H.norm();
  for (int k = N - 1; k >= 0; --k) {
    T.row(k) = t;
    const MN Fz = F - z[k] * MN::Identity();
    t = t * Fz;
    scale *= Fz.norm();
  }
  if (!(t.norm() <= 1e-9 * scale)) return false;
  Fw.setZero();
  for (int k = 0; k < N; ++k) {
    Fw(k, k) = z[k];
    if (k > 0) Fw(k, k - 1) = 1;
  }
  Gw = T * G;
  return Gw.allFinite();
}
}  // namespace

Status l1_design(const L1Params& p, const L1Plant& plant, const AttitudeAxisParams& g, L1Design& d,
                 bool want_cascade) {
  const double vals[] = {p.omega_c, p.leak, p.u_limit, p.Ts, plant.inertia, plant.motor_tau};
  for (double v : vals)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  if (validate(g.angle) != Status::ok || validate(g.rate) != Status::ok) return Status::invalid_input;
  const double J0 = plant.inertia, tm = plant.motor_tau, T = p.Ts;
  const double kP1 = g.rate.kp, kI1 = g.rate.ki, kP2 = g.angle.kp, kI2 = g.angle.ki, kD = g.angle.kd,
               td = g.angle.tau_d;
  // x = [phi, w, tau, x_I1, x_I2, x_D]
  M6 A = M6::Zero();
  A(0, 1) = 1;        // phi' = w
  A(1, 2) = 1 / J0;   // w' = tau / J0
  // tau' = (u_b - tau)/tm, u_b = kP1 (kP2 (r - phi) + kI2 x_I2 - kD x_D - w) + kI1 x_I1
  A(2, 0) = -kP1 * kP2 / tm;
  A(2, 1) = -kP1 / tm;
  A(2, 2) = -1 / tm;
  A(2, 3) = kI1 / tm;
  A(2, 4) = kP1 * kI2 / tm;
  A(2, 5) = -kP1 * kD / tm;
  // x_I1' = kP2 (r - phi) + kI2 x_I2 - kD x_D - w
  A(3, 0) = -kP2;
  A(3, 1) = -1;
  A(3, 4) = kI2;
  A(3, 5) = -kD;
  // x_I2' = r - phi
  A(4, 0) = -1;
  // x_D' = (w - x_D)/td
  A(5, 1) = 1 / td;
  A(5, 5) = -1 / td;
  V6 Bm = V6::Zero();
  Bm(2) = 1 / tm;
  V6 Br;
  Br << 0, 0, kP1 * kP2 / tm, kP2, 1, 0;
  // B_um: Gram-Schmidt of the unit vectors against B_m, keeping five.
  M65 Bum;
  {
    const V6 bm = Bm.normalized();
    int c = 0;
    for (int i = 0; i < 6 && c < 5; ++i) {
      V6 v = V6::Unit(i) - bm * bm(i);
      for (int j = 0; j < c; ++j) v -= Bum.col(j) * Bum.col(j).dot(v);
      if (v.norm() < 1e-6) continue;
      Bum.col(c++) = v.normalized();
    }
    if (c != 5) return Status::singular;
  }
  const Poly delta = cm::charpoly<6>(A);
  if (!cm::hurwitz(delta, 6)) return Status::singular;

  // e^{A Ts} and Phi = int_0^Ts e^{A t} dt from one exponential.
  M6 eAT, Phi;
  cm::zoh<6, 6>(A, M6::Identity(), T, eAT, Phi);
  M6 Bfull;
  Bfull.col(0) = Bm;
  Bfull.rightCols<5>() = Bum;
  // K = -[B_m B_um]^-1 Phi^-1 e^{A Ts}
  const M6 K = -Bfull.partialPivLu().solve(Phi.partialPivLu().solve(eAT));

  // H1^-1 H2 with C(s): common denominator (s+wc)^2 (s+leak)^2 M(s), N1 = s^2 M.
  const double wc = p.omega_c, eps = p.leak;
  const Poly N1 = numerator(A, Bm, delta);
  if (origin_zeros(N1, wc) != 2) return Status::singular;
  Poly M = shift_down(N1, 2);
  const int degM = cm::poly_degree(M);
  if (degM != 1) return Status::singular;  // structure of this loop: M ~ (td s + 1)
  Poly den = cm::poly_mul(cm::poly_mul(cm::poly_linear(wc), cm::poly_linear(wc)),
                          cm::poly_mul(cm::poly_linear(eps), cm::poly_linear(eps)));
  den = cm::poly_mul(den, M);
  const int n = cm::poly_degree(den);  // 5
  if (n != 5) return Status::singular;
  const double lead = den[n];
  for (auto& c : den) c /= lead;
  Eigen::Matrix<double, 5, 5> Ao = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 5, 5> Bo;
  Eigen::Matrix<double, 5, 1> Co = Eigen::Matrix<double, 5, 1>::Zero(), Do;
  // observable canonical form: x1 is the output
  for (int i = 0; i < n; ++i) {
    Ao(i, 0) = -den[n - 1 - i];
    if (i + 1 < n) Ao(i, i + 1) = 1;
  }
  Co(0) = 1;
  for (int j = 0; j < 5; ++j) {
    const Poly N2 = numerator(A, Bum.col(j), delta);
    const int kz = origin_zeros(N2, wc);
    d.origin_zeros[j] = kz;
    // numerator: wc^2 (N2 / s^kz) (s + leak)^kz / lead
    Poly num = shift_down(N2, kz);
    for (int k = 0; k < kz; ++k) num = cm::poly_mul(num, cm::poly_linear(eps));
    for (auto& c : num) c *= wc * wc / lead;
    if (cm::poly_degree(num, 0) > n) return Status::singular;
    // the s^5 coefficient of N2_j is B_um(0, j) (the traces of A - b C_m and A differ by b_0):
    // a channel whose input does not enter phi' (B_um(0, j) = 0, every one but phi's) is
    // strictly proper, D_j = 0 exactly (the update's cascade form skips those four products)
    Do(j) = Bum(0, j) == 0 ? 0 : num[n];
    for (int i = 0; i < n; ++i) Bo(i, j) = num[n - 1 - i] - Do(j) * den[n - 1 - i];
  }
  Eigen::Matrix<double, 5, 5> Fu, Gu;
  cm::zoh<5, 5>(Ao, Bo, T, Fu, Gu);
  // C(s) = wc^2 / (s^2 + 2 wc s + wc^2), observable form
  Eigen::Matrix<double, 2, 2> Ac;
  Ac << -2 * wc, 1, -wc * wc, 0;
  Eigen::Matrix<double, 2, 1> Bc(0, wc * wc), Fcb;
  Eigen::Matrix<double, 2, 2> Fc;
  cm::zoh<2, 1>(Ac, Bc, T, Fc, Fcb);

  // both filters in cascade form: C(s) has the double pole -wc, C H1^-1 H2 the poles of
  // (s + wc)^2 (s + leak)^2 M(s) (M's root: -M[0] / M[1]); kept dense if that fails
  const double zc = std::exp(-wc * T), ze = std::exp(-eps * T), zm = std::exp(-M[0] / M[1] * T);
  const double zs_c[2] = {zc, zc};
  const double zs_u[5] = {zm, ze, ze, zc, zc};
  Eigen::Matrix<double, 2, 2> Fc_w;
  Eigen::Matrix<double, 2, 1> Gc_w;
  Eigen::Matrix<double, 5, 5> Fu_w, Gu_w;
  const bool cascade = want_cascade && to_cascade<2, 1>(Fc, Fcb, Eigen::Vector2d(1, 0), zs_c, Fc_w, Gc_w) &&
                       to_cascade<5, 5>(Fu, Gu, Co, zs_u, Fu_w, Gu_w);
  if (cascade) {
    Fc = Fc_w;
    Fcb = Gc_w;
    Fu = Fu_w;
    Gu = Gu_w;
  }

  d.Am = A.cast<real>();
  d.Bm = Bm.cast<real>();
  d.Br = Br.cast<real>();
  d.Bum = Bum.cast<real>();
  d.eAT = eAT.cast<real>();
  d.Phi = Phi.cast<real>();
  d.K = K.cast<real>();
  d.PhiBr = (Phi * Br).cast<real>();
  d.PhiBm = (Phi * Bm).cast<real>();
  d.PhiBum = (Phi * Bum).cast<real>();
  d.Fc = Fc.cast<real>();
  d.Gc = Fcb.cast<real>();
  d.Hc = cascade ? Vec2(0, 1) : Vec2(1, 0);
  d.Fu = Fu.cast<real>();
  d.Gu = Gu.cast<real>();
  d.Hu = cascade ? Vec5(Vec5::Unit(4)) : Vec5(Co.cast<real>());
  d.Du = Do.cast<real>();
  l1_detect_form(d);
  d.motor_alpha = real(1 - std::exp(-T / tm));
  d.Ts = p.Ts;
  d.u_limit = p.u_limit;
  return Status::ok;
}
#endif  // !DQ_NO_DOUBLE

namespace {
// The coefficients of the matrices the update reads, one table and one loop (init-time:
// kept small rather than a loop per matrix type)
DQ_COLD bool design_finite(const L1Design& d) {
  const real* const data[] = {d.K.data(),  d.eAT.data(), d.PhiBr.data(), d.PhiBm.data(), d.PhiBum.data(),
                              d.Fc.data(), d.Gc.data(),  d.Hc.data(),    d.Fu.data(),    d.Gu.data(),
                              d.Hu.data(), d.Du.data()};
  const int size[] = {int(d.K.size()),  int(d.eAT.size()), int(d.PhiBr.size()), int(d.PhiBm.size()),
                      int(d.PhiBum.size()), int(d.Fc.size()), int(d.Gc.size()), int(d.Hc.size()),
                      int(d.Fu.size()),  int(d.Gu.size()),  int(d.Hu.size()),    int(d.Du.size())};
  for (int k = 0; k < 12; ++k)
    for (int i = 0; i < size[k]; ++i)
      if (!std::isfinite(data[k][i])) return false;
  return true;
}
}  // namespace

DQ_COLD Status validate(const L1Design& d, const L1Params& p) {
  const bool finite = design_finite(d);
  if (!finite || !(d.motor_alpha > 0 && d.motor_alpha < 1)) return Status::invalid_input;
  const real tol = real(1e-6);
  if (!(std::abs(d.Ts - p.Ts) <= tol * p.Ts) || !(std::abs(d.u_limit - p.u_limit) <= tol * p.u_limit))
    return Status::invalid_input;
  return Status::ok;
}

DQ_COLD void l1_detect_form(L1Design& d) {
  bool c = d.Hc == Vec2(0, 1) && d.Hu == Vec5(Vec5::Unit(4));
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      if (j != i) c = c && d.Fu(i, j) == (j == i - 1 ? real(1) : real(0));
  c = c && d.Fc(0, 1) == 0 && d.Fc(1, 0) == 1;
  for (int j = 1; j < 5; ++j) c = c && d.Du[j] == 0;
  d.cascade = c;
}

Vec6 l1_measured_state(const L1State& s, const L1Input& in) {
  Vec6 x;
  x << in.phi, in.w, s.tau_model, in.x_I1, in.x_I2, in.x_D;
  return x;
}

L1Output l1_update(const L1Design& d, L1State& s, const L1Input& in) {
  L1Output o;
  l1_update_into(d, s, in, o);
  return o;
}

namespace {
// The filters of a design in another form (not the flight path of l1_design's: kept small):
// reads o.sigma_m, o.sigma_um, writes o.u_matched, o.u_unmatched.
DQ_COLD __attribute__((noinline)) void dense_filters(const L1Design& d, L1State& s, L1Output& o) {
  // (loops, not unrolled: z+ = F z + G u, y = H . z+ + D . u)
  real zc[2], zu[5];
  real ym = 0, yu = 0;
  for (int i = 0; i < 2; ++i) {
    real a = d.Gc[i] * o.sigma_m;
    for (int j = 0; j < 2; ++j) a += d.Fc(i, j) * s.zc[j];
    zc[i] = a;
  }
  for (int i = 0; i < 5; ++i) {
    real a = 0;
    for (int j = 0; j < 5; ++j) a += d.Fu(i, j) * s.zu[j] + d.Gu(i, j) * o.sigma_um[j];
    zu[i] = a;
  }
  for (int i = 0; i < 2; ++i) s.zc[i] = zc[i], ym += d.Hc[i] * zc[i];
  for (int i = 0; i < 5; ++i) s.zu[i] = zu[i], yu += d.Hu[i] * zu[i] + d.Du[i] * o.sigma_um[i];
  o.u_matched = -ym;
  o.u_unmatched = -yu;
}
}  // namespace

// x, x_tilde and [s1; s2] are locals (fixed-size expressions: in registers), the outputs
// stored once at the end: no store to o between the loads of the design's coefficients,
// so none is loaded again.
void l1_update_into(const L1Design& d, L1State& s, const L1Input& in, L1Output& o) {
  const Vec6 x = l1_measured_state(s, in);
  // x_tilde = xh - x, with xh(0) = x0 (x_hat itself is written below)
  Vec6 xt;
  if (__builtin_expect(s.primed, 1)) {
    xt = s.x_hat - x;
  } else {
    xt = x - x;
    s.primed = true;
  }
  // [s1; s2] = -[B_m B_um]^-1 Phi^-1 e^{A Ts} x_tilde   (eq. 4.2)
  const Vec6 sig = d.K * xt;
  const real s1 = sig(0);
  const Vec5 s2 = sig.tail<5>();
  // u_a = -C(s) s1 - C(s) H1^-1 H2 s2   (eq. 4.3)
  real um, uu;
  if (d.cascade) {
    // chains of first-order sections: z_k+ = F_kk z_k + z_{k-1} + G_k . u, y = z_{n-1}+
    const real c0 = s.zc[0], c1 = s.zc[1];
    const real zc0 = d.Fc(0, 0) * c0 + d.Gc[0] * s1;
    const real zc1 = d.Fc(1, 1) * c1 + c0 + d.Gc[1] * s1;
    s.zc = Vec2(zc0, zc1);
    um = -zc1;
    Vec5 zn;
    zn[0] = d.Fu(0, 0) * s.zu[0] + d.Gu.row(0).dot(s2);
    for (int k = 1; k < 5; ++k) zn[k] = d.Fu(k, k) * s.zu[k] + s.zu[k - 1] + d.Gu.row(k).dot(s2);
    s.zu = zn;
    uu = -(zn[4] + d.Du[0] * s2[0]);  // (D_j = 0 for j > 0 in this form)
  } else {
    o.sigma_m = s1;
    o.sigma_um = s2;
    dense_filters(d, s, o);
    um = o.u_matched;
    uu = o.u_unmatched;
  }
  real ua = um + uu;
  bool limited = false;
  if (ua > d.u_limit) ua = d.u_limit, limited = true;
  if (ua < -d.u_limit) ua = -d.u_limit, limited = true;
  // xh(k+1) = e^{A Ts} xh + Phi (B_r r + B_m (u_a + s1) + B_um s2); with [s1; s2] = K x_tilde
  // and Phi [B_m B_um] K = -e^{A Ts}, Phi (B_m s1 + B_um s2) = -e^{A Ts} x_tilde, so
  //   xh(k+1) = e^{A Ts} x + Phi B_r r + Phi B_m u_a
  // (the adaptation resets the prediction onto the measured state; tests/cpp check the two forms)
  s.x_hat = d.eAT * x + d.PhiBr * in.r + d.PhiBm * ua;
  o.x_tilde = xt;
  o.sigma_m = s1;
  o.sigma_um = s2;
  o.u_matched = um;
  o.u_unmatched = uu;
  o.u_a = ua;
  o.limited = limited;
}

void l1_commit(const L1Design& d, L1State& s, real u_total) {
  // motor model: tau(k+1) = tau + (1 - e^{-Ts/tm}) (u - tau)
  s.tau_model += d.motor_alpha * (u_total - s.tau_model);
}

real l1_filter_dc_gain(const L1Design& d) {
  // y = Hc (I - Fc)^-1 Gc at z = 1 (output read after the update)
  return d.Hc.dot((Mat2::Identity() - d.Fc).partialPivLu().solve(d.Gc));
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
