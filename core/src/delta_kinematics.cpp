// Delta kinematics (Haberfeld 2017, section 3.2), re-derived in each arm's own
// frame. See delta_kinematics.hpp for conventions.
#include "dq/delta_kinematics.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

#include "dq/float_math.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

namespace {

const real kNaN = std::numeric_limits<real>::quiet_NaN();

// Point p expressed in arm i's frame: Rz(-phi_i) p.
inline void to_arm_frame(int i, const Vec3& p, real& x, real& y) {
  x = kDeltaCos[i] * p.x() + kDeltaSin[i] * p.y();
  y = -kDeltaSin[i] * p.x() + kDeltaCos[i] * p.y();
}

// Rz(phi_i) applied to a vector [a, 0, c] of the arm's plane.
inline Vec3 from_arm_plane(int i, real a, real c) { return Vec3(kDeltaCos[i] * a, kDeltaSin[i] * a, c); }

// Singular-value threshold on J_p relative to its largest singular value.
inline real singular_rcond() { return std::sqrt(kEps); }

}  // namespace

DQ_COLD Status validate(const DeltaGeometry& g) {
  const real lengths[4] = {g.base_radius, g.platform_radius, g.upper_arm, g.lower_arm};
  for (real v : lengths) {
    if (!std::isfinite(v) || !(v >= kDeltaLengthMin && v <= kDeltaLengthMax)) return Status::invalid_input;
  }
  if (!std::isfinite(g.theta_min) || !std::isfinite(g.theta_max) || !(g.theta_min < g.theta_max))
    return Status::invalid_input;
  if (!std::isfinite(g.passive_max) || !(g.passive_max > 0) || g.passive_max > kPi / 2)
    return Status::invalid_input;
  if (!(g.lower_arm > std::fabs(g.base_radius - g.platform_radius) - g.upper_arm)) return Status::invalid_input;
  return Status::ok;
}

Vec3 delta_elbow(const DeltaGeometry& g, int i, real theta_i) {
  real s, c;
  sin_cos(theta_i, s, c);
  return from_arm_plane(i, g.base_radius + g.upper_arm * c, -g.upper_arm * s);
}

namespace {

// Loop closure of arm i solved for t = tan(theta_i / 2) (the caller takes
// theta_i = 2 atan(t)); y_local is the platform joint's coordinate along the
// hinge axis (for the passive check). false when the point is out of reach.
inline bool closure_half_angle(const DeltaGeometry& g, int i, const Vec3& p_D, real& t, real& y_local) {
  real x, y;
  to_arm_frame(i, p_D, x, y);
  y_local = y;
  const real z = p_D.z();
  const real L = g.upper_arm;
  const real l = g.lower_arm;
  // Loop closure |P_i - elbow_i|^2 = l^2 in the arm frame, with
  // u = x + r - R the radial offset of the platform joint from the hinge:
  //   E cos(theta) + F sin(theta) + G = 0   (eq. 3.2, re-derived)
  //   E = -2 u L,  F = 2 z L,  G = u^2 + y^2 + z^2 + L^2 - l^2
  const real u = x + g.platform_radius - g.base_radius;
  const real E = -2 * u * L;
  const real F = 2 * z * L;
  const real G = u * u + y * y + z * z + L * L - l * l;
  const real disc = E * E + F * F - G * G;
  if (!(disc >= 0)) return false;  // also catches NaN input
  // Tangent half-angle t = tan(theta/2): P(t) = (G - E) t^2 + 2 F t + (G + E) = 0.
  // On a root, d/dtheta of the closure residual equals P'(t)/2 = +-sqrt(disc)
  // for t = (-F +- sqrt(disc)) / (G - E). The knee-out branch (elbow on the
  // outer side of the hinge-to-joint line) is where the residual decreases,
  // -u sin(theta) - z cos(theta) > 0, i.e. the root t = (-F - sqrt(disc)) / (G - E).
  // Cancellation-free: for F < 0 use the equal form (G + E) / (sqrt(disc) - F).
  // t = -inf (G = E, F >= 0) gives theta = -pi: the arm straight up.
  const real sq = std::sqrt(disc);
  t = (F < 0) ? (G + E) / (sq - F) : -(F + sq) / (G - E);
  return true;
}

inline bool ik_arm(const DeltaGeometry& g, int i, const Vec3& p_D, real& theta_i, real& y_local) {
  real t;
  if (!closure_half_angle(g, i, p_D, t, y_local)) return false;
  theta_i = 2 * atan_r(t);
  return true;
}

inline real passive_bound(const DeltaGeometry& g);

// Joint limits, then |y_local| <= pbound. pbound < 0: the bound
// l sin(passive_max) made only when a joint is beyond 0.63 l x (x = passive_max): below that
// every joint is within it, as sin(x) >= 2x/pi on [0, pi/2] (2/pi = 0.6366: a margin far
// beyond float rounding), so the verdicts are those with the bound made first.
inline Status limits_status(const DeltaGeometry& g, const Vec3& theta, const Vec3& y_local, real pbound) {
  for (int i = 0; i < 3; ++i) {
    if (!(theta[i] >= g.theta_min && theta[i] <= g.theta_max)) return Status::joint_limit;
  }
  real bound = pbound;
  if (bound < 0) {
    const real within = real(0.63) * (g.lower_arm * g.passive_max);
    bool all_within = true;
    for (int i = 0; i < 3; ++i) all_within = all_within && std::fabs(y_local[i]) <= within;  // (NaN: not)
    if (all_within) return Status::ok;
    bound = passive_bound(g);
  }
  for (int i = 0; i < 3; ++i) {
    if (!(std::fabs(y_local[i]) <= bound)) return Status::passive_limit;
  }
  return Status::ok;
}

// |y_local| <= l sin(passive_max): the passive swing bound as a distance.
inline real passive_bound(const DeltaGeometry& g) {
  real s, c;
  sin_cos(g.passive_max, s, c);
  return g.lower_arm * s;
}

// Sphere centre i: the elbow moved inward by the platform joint's offset,
// C_i = Rz(phi_i) [R - r + L cos(theta_i), 0, -L sin(theta_i)].
inline Vec3 sphere_centre(const DeltaGeometry& g, int i, real c, real s) {
  return from_arm_plane(i, g.base_radius - g.platform_radius + g.upper_arm * c, -g.upper_arm * s);
}

// Assembly mode. For given joint angles the three spheres |p - C_i| = l meet in
// two points, mirror images across the plane through the centres C_i; forward
// kinematics keeps the lower one (the arm hangs below the base). A point whose
// per-arm solutions put it on the upper side of that plane closes every chain
// in the other assembly mode: those angles place the platform elsewhere (at the
// mirror point), so the point is not reachable in this mode. With n = (C_2 -
// C_1) x (C_3 - C_1), FK's root lies on the side of -n when n_z > 0 and of +n
// otherwise; a point on the plane (both roots one, within rounding) passes.
inline bool lower_assembly(const DeltaGeometry& g, const Vec3& p_D, const real* c, const real* s) {
  const Vec3 C0 = sphere_centre(g, 0, c[0], s[0]);
  const Vec3 n = (sphere_centre(g, 1, c[1], s[1]) - C0).cross(sphere_centre(g, 2, c[2], s[2]) - C0);
  const real side = n.dot(p_D - C0);
  const real tol = singular_rcond() * n.norm() * (g.base_radius + g.upper_arm + g.lower_arm);
  return n.z() > 0 ? side <= tol : side >= -tol;
}

// pbound < 0: the passive bound made only when a joint needs it (limits_status).
inline Status ik_point(const DeltaGeometry& g, const Vec3& p_D, Vec3& theta, bool check_limits, real pbound) {
  Vec3 y_local;
  real c[3], s[3];
  for (int i = 0; i < 3; ++i) {
    real t;
    if (!closure_half_angle(g, i, p_D, t, y_local[i])) {
      theta.setConstant(kNaN);
      return p_D.allFinite() ? Status::unreachable : Status::invalid_input;
    }
    theta[i] = 2 * atan_r(t);
    // cos, sin of theta = 2 atan(t) from t itself: (1 - t^2) / (1 + t^2), 2 t / (1 + t^2)
    // (the arm straight up, |t| huge or infinite, through the functions)
    if (std::fabs(t) < real(1e6)) {
      const real k = real(1) / (1 + t * t);
      c[i] = (1 - t * t) * k;
      s[i] = 2 * t * k;
    } else {
      sin_cos(theta[i], s[i], c[i]);
    }
  }
  if (!lower_assembly(g, p_D, c, s)) {
    theta.setConstant(kNaN);
    return Status::unreachable;
  }
  if (!check_limits) return Status::ok;
  return limits_status(g, theta, y_local, pbound);
}

// Sphere centres C_i = elbow_i - Rz(phi_i)[r, 0, 0] and their trilateration.
// The link vectors are then s_i = p - C_i.
struct FkWork {
  Vec3 C[3];
  real c[3], s[3];  // cos, sin of theta_i
};

// Forward kinematics of m points from their joint angles' cosines and sines
// (cs[3j+i], sn[3j+i]): the platform lies on the three spheres |p - C_i| = l.
// Differences of the sphere equations give two planes a_k . p = b_k:
//   a_1 = C_2 - C_1, b_1 = (|C_2|^2 - |C_1|^2) / 2, likewise a_2, b_2 with C_3;
// they meet in the line p = p0 + t n, n = a_1 x a_2, with
//   p0 = (b_1 (a_2 x n) + b_2 (n x a_1)) / |n|^2,
// and |p0 + t n - C_1|^2 = l^2 is a quadratic in t; the root below the base is
// kept. Coincident or collinear centres (|n| ~ 0): singular; no real root:
// unreachable; rows that fail are NaN. Straight-line, branch-free code with a
// short dependency chain (one division, one square root), so the compiler
// pipelines (and vectorises) across points; single points go through it too.
inline void fk_chunk(const DeltaGeometry& g, std::size_t m, const real* cs, const real* sn, const bool* finite,
                     real* pout, Status* st) {
  const real scale = g.base_radius + g.upper_arm + g.lower_arm;
  const real tol = singular_rcond() * scale * scale;
  const real tol2 = tol * tol;
  const real l2 = g.lower_arm * g.lower_arm;
  for (std::size_t j = 0; j < m; ++j) {
    real cx[3], cy[3], cz[3];
    for (int i = 0; i < 3; ++i) {
      const Vec3 c = sphere_centre(g, i, cs[3 * j + i], sn[3 * j + i]);
      cx[i] = c.x();
      cy[i] = c.y();
      cz[i] = c.z();
    }
    const real a1x = cx[1] - cx[0], a1y = cy[1] - cy[0], a1z = cz[1] - cz[0];
    const real a2x = cx[2] - cx[0], a2y = cy[2] - cy[0], a2z = cz[2] - cz[0];
    const real q0 = cx[0] * cx[0] + cy[0] * cy[0] + cz[0] * cz[0];
    const real b1 = (cx[1] * cx[1] + cy[1] * cy[1] + cz[1] * cz[1] - q0) / 2;
    const real b2 = (cx[2] * cx[2] + cy[2] * cy[2] + cz[2] * cz[2] - q0) / 2;
    const real nx = a1y * a2z - a1z * a2y, ny = a1z * a2x - a1x * a2z, nz = a1x * a2y - a1y * a2x;
    const real nn = nx * nx + ny * ny + nz * nz;
    const bool ok_n = nn > tol2;
    const real inv = real(1) / (ok_n ? nn : real(1));
    // p0 = (b1 (a2 x n) + b2 (n x a1)) / |n|^2
    const real p0x = (b1 * (a2y * nz - a2z * ny) + b2 * (ny * a1z - nz * a1y)) * inv;
    const real p0y = (b1 * (a2z * nx - a2x * nz) + b2 * (nz * a1x - nx * a1z)) * inv;
    const real p0z = (b1 * (a2x * ny - a2y * nx) + b2 * (nx * a1y - ny * a1x)) * inv;
    const real wx = p0x - cx[0], wy = p0y - cy[0], wz = p0z - cz[0];
    const real nw = nx * wx + ny * wy + nz * wz;
    const real disc = nw * nw - nn * (wx * wx + wy * wy + wz * wz - l2);
    const bool ok_d = disc >= 0;
    const real sq = std::sqrt(ok_d ? disc : real(0));
    const real t = (nz > 0 ? -nw - sq : -nw + sq) * inv;
    const bool ok = finite[j] && ok_n && ok_d;
    pout[3 * j] = ok ? p0x + t * nx : kNaN;
    pout[3 * j + 1] = ok ? p0y + t * ny : kNaN;
    pout[3 * j + 2] = ok ? p0z + t * nz : kNaN;
    st[j] = !finite[j] ? Status::invalid_input : (!ok_n ? Status::singular : (!ok_d ? Status::unreachable : Status::ok));
  }
}

// FK of one point from cos/sin already in w.c, w.s; fills the centres w.C.
inline Status fk_from_trig(const DeltaGeometry& g, Vec3& p_D, FkWork& w) {
  for (int i = 0; i < 3; ++i) w.C[i] = sphere_centre(g, i, w.c[i], w.s[i]);
  const bool finite = true;
  Status st;
  fk_chunk(g, 1, w.c, w.s, &finite, p_D.data(), &st);
  return st;
}

inline Status fk_point(const DeltaGeometry& g, const Vec3& theta, Vec3& p_D, FkWork& w) {
  if (!theta.allFinite()) {
    p_D.setConstant(kNaN);
    return Status::invalid_input;
  }
  for (int i = 0; i < 3; ++i) sin_cos(theta[i], w.s[i], w.c[i]);
  return fk_from_trig(g, p_D, w);
}

inline Status fk_limits(const DeltaGeometry& g, const Vec3& p_D, const Vec3& theta, real pbound) {
  Vec3 y_local;
  for (int i = 0; i < 3; ++i) {
    real x;
    to_arm_frame(i, p_D, x, y_local[i]);
  }
  return limits_status(g, theta, y_local, pbound);
}

// J_p (rows s_i^T), J_q (s_i . e_i) from a solved FK.
inline void jacobian_parts_from(const DeltaGeometry& g, const Vec3& p_D, const FkWork& w, DeltaJacobianParts& out) {
  for (int i = 0; i < 3; ++i) {
    const Vec3 si = p_D - w.C[i];
    const Vec3 ei = from_arm_plane(i, -g.upper_arm * w.s[i], -g.upper_arm * w.c[i]);
    out.Jp.row(i) = si.transpose();
    out.Jq[i] = si.dot(ei);
  }
}

// Scale-free conditioning of J_p: |det| / prod(row norms) (Hadamard ratio, in
// [0, 1]; 0 exactly at a direct singularity).
inline real hadamard_ratio(const Mat3& Jp) {
  const real den = Jp.row(0).norm() * Jp.row(1).norm() * Jp.row(2).norm();
  return den > 0 ? std::fabs(Jp.determinant()) / den : real(0);
}

inline bool jacobian_conditioned(const DeltaJacobianParts& parts) {
  return hadamard_ratio(parts.Jp) > singular_rcond();
}

// eq. 3.6: J = J_p^-1 J_q (Jp_inv: J_p^-1)
inline Status jacobian_from_inverse(const Mat3& Jp_inv, const Vec3& Jq, Mat3& J) {
  J = Jp_inv * Jq.asDiagonal();
  return J.allFinite() ? Status::ok : Status::singular;
}

inline Status jacobian_from_parts(const DeltaJacobianParts& parts, Mat3& J) {
  if (!jacobian_conditioned(parts)) {
    J.setConstant(kNaN);
    return Status::singular;
  }
  return jacobian_from_inverse(parts.Jp.inverse(), parts.Jq, J);
}

inline Status inverse_jacobian_from_parts(const DeltaGeometry& g, const DeltaJacobianParts& parts, Mat3& Jinv) {
  const real tol = singular_rcond() * g.upper_arm * g.lower_arm;
  for (int i = 0; i < 3; ++i) {
    if (!(std::fabs(parts.Jq[i]) > tol)) {
      Jinv.setConstant(kNaN);
      return Status::singular;
    }
  }
  // J^-1 = J_q^-1 J_p
  Jinv = parts.Jq.cwiseInverse().asDiagonal() * parts.Jp;
  return Status::ok;
}

}  // namespace

Status delta_ik_arm(const DeltaGeometry& g, int i, const Vec3& p_D, real& theta_i) {
  real y;
  return ik_arm(g, i, p_D, theta_i, y) ? Status::ok : Status::unreachable;
}

Vec3 delta_passive_angles(const DeltaGeometry& g, const Vec3& p_D) {
  Vec3 beta;
  for (int i = 0; i < 3; ++i) {
    real x, y;
    to_arm_frame(i, p_D, x, y);
    // The hinge axis of arm i is its local y axis; the link's component along
    // it is the platform joint's local y (the elbow has none), so
    // sin(beta_i) = y_i / l.
    real s = y / g.lower_arm;
    s = s > 1 ? 1 : (s < -1 ? -1 : s);
    beta[i] = std::asin(s);
  }
  return beta;
}

Status delta_check_limits(const DeltaGeometry& g, const Vec3& p_D, const Vec3& theta) {
  return fk_limits(g, p_D, theta, passive_bound(g));
}

Status delta_ik(const DeltaGeometry& g, const Vec3& p_D, Vec3& theta, bool check_limits) {
  return ik_point(g, p_D, theta, check_limits, real(-1));  // (the bound made when a joint needs it)
}

Status delta_fk(const DeltaGeometry& g, const Vec3& theta, Vec3& p_D, bool check_limits) {
  FkWork w;
  const Status s = fk_point(g, theta, p_D, w);
  if (s != Status::ok || !check_limits) return s;
  return fk_limits(g, p_D, theta, passive_bound(g));
}

DeltaJacobianParts delta_jacobian_parts(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D) {
  FkWork w;
  for (int i = 0; i < 3; ++i) {
    sin_cos(theta[i], w.s[i], w.c[i]);
    w.C[i] = sphere_centre(g, i, w.c[i], w.s[i]);
  }
  DeltaJacobianParts out;
  jacobian_parts_from(g, p_D, w, out);
  return out;
}

Status delta_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& J) {
  return jacobian_from_parts(delta_jacobian_parts(g, theta, p_D), J);
}

Status delta_pose(const DeltaGeometry& g, const Vec3& theta, DeltaPose& out) {
  FkWork w;
  const Status st = fk_point(g, theta, out.p_D, w);
  if (st != Status::ok) return st;
  out.theta = theta;
  out.cos_theta = Vec3(w.c[0], w.c[1], w.c[2]);
  out.sin_theta = Vec3(w.s[0], w.s[1], w.s[2]);
  jacobian_parts_from(g, out.p_D, w, out.parts);
  const Mat3& S = out.parts.Jp;
  const Vec3 s0 = S.row(0).transpose(), s1 = S.row(1).transpose(), s2 = S.row(2).transpose();
  const Vec3 c0 = s1.cross(s2);
  out.det_Jp = s0.dot(c0);
  const real inv = real(1) / out.det_Jp;
  out.Jp_inv.col(0) = c0 * inv;
  out.Jp_inv.col(1) = s2.cross(s0) * inv;
  out.Jp_inv.col(2) = s0.cross(s1) * inv;
  // jacobian_conditioned with the determinant above, squared: det^2 > eps prod |s_i|^2 is
  // |det| / prod |s_i| > sqrt(eps) without the roots and the division
  const real q = s0.squaredNorm() * s1.squaredNorm() * s2.squaredNorm();
  out.jacobian = out.det_Jp * out.det_Jp > kEps * q ? Status::ok : Status::singular;
  return st;
}

Status delta_jacobian(const DeltaPose& pose, Mat3& J) {
  if (pose.jacobian != Status::ok) {
    J.setConstant(kNaN);
    return pose.jacobian;
  }
  return jacobian_from_inverse(pose.Jp_inv, pose.parts.Jq, J);
}

Status delta_inverse_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& Jinv) {
  return inverse_jacobian_from_parts(g, delta_jacobian_parts(g, theta, p_D), Jinv);
}

namespace {
inline void store(real* out, const Vec3& v) {
  out[0] = v[0];
  out[1] = v[1];
  out[2] = v[2];
}
inline Vec3 load(const real* in) { return Vec3(in[0], in[1], in[2]); }
}  // namespace

namespace {

void std_atan(real* x, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) x[k] = std::atan(x[k]);
}
void std_sincos(const real* x, real* s, real* c, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    s[k] = std::sin(x[k]);
    c[k] = std::cos(x[k]);
  }
}
const DeltaMathKernels kStdKernels{&std_atan, &std_sincos};

// Points per chunk: the elementwise kernels see 3 * kChunk values at a time.
constexpr std::size_t kChunk = 32;

inline const DeltaMathKernels& kernels_or_std(const DeltaMathKernels* k) { return k ? *k : kStdKernels; }

// Fill trig of a chunk of joint vectors; invalid (non-finite) rows get zeros
// and are flagged in `finite`.
inline void chunk_trig(const DeltaMathKernels& km, const real* theta, std::size_t m, real* s, real* c,
                       bool* finite) {
  real x[3 * kChunk];
  for (std::size_t j = 0; j < m; ++j) {
    finite[j] = std::isfinite(theta[3 * j]) && std::isfinite(theta[3 * j + 1]) && std::isfinite(theta[3 * j + 2]);
    for (int i = 0; i < 3; ++i) x[3 * j + i] = finite[j] ? theta[3 * j + i] : real(0);
  }
  km.sincos(x, s, c, 3 * m);
}

}  // namespace

std::size_t delta_ik_batch(const DeltaGeometry& g, const real* p_D, real* theta, Status* status, std::size_t n,
                           bool check_limits, const DeltaMathKernels* kernels) {
  const DeltaMathKernels& km = kernels_or_std(kernels);
  const real pbound = passive_bound(g);
  std::size_t bad = 0;
  for (std::size_t k0 = 0; k0 < n; k0 += kChunk) {
    const std::size_t m = (n - k0 < kChunk) ? n - k0 : kChunk;
    real t[3 * kChunk];
    real yl[3 * kChunk];
    bool reach[kChunk];
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 p = load(p_D + 3 * (k0 + j));
      reach[j] = true;
      for (int i = 0; i < 3; ++i) {
        if (!closure_half_angle(g, i, p, t[3 * j + i], yl[3 * j + i])) {
          reach[j] = false;
          t[3 * j + i] = 0;
        }
      }
    }
    km.atan(t, 3 * m);
    real th2[3 * kChunk], sn[3 * kChunk], cs[3 * kChunk];
    for (std::size_t q = 0; q < 3 * m; ++q) th2[q] = 2 * t[q];
    km.sincos(th2, sn, cs, 3 * m);
    for (std::size_t j = 0; j < m; ++j) {
      const Vec3 th(th2[3 * j], th2[3 * j + 1], th2[3 * j + 2]);
      const Vec3 p = load(p_D + 3 * (k0 + j));
      Status s = p.allFinite() ? Status::unreachable : Status::invalid_input;
      if (reach[j] && lower_assembly(g, p, cs + 3 * j, sn + 3 * j)) {
        s = check_limits ? limits_status(g, th, Vec3(yl[3 * j], yl[3 * j + 1], yl[3 * j + 2]), pbound) : Status::ok;
      }
      store(theta + 3 * (k0 + j), s == Status::ok ? th : Vec3::Constant(kNaN));
      status[k0 + j] = s;
      bad += (s != Status::ok);
    }
  }
  return bad;
}

namespace {

// Solve FK chunk by chunk (trig through the kernels) and hand each point to
// `use(k, p, w)`, which returns its final status and writes its output;
// points whose FK failed get `fail(k)`.
template <class Use, class Fail>
std::size_t for_each_fk(const DeltaGeometry& g, const real* theta, Status* status, std::size_t n,
                        const DeltaMathKernels* kernels, Use&& use, Fail&& fail) {
  const DeltaMathKernels& km = kernels_or_std(kernels);
  std::size_t bad = 0;
  for (std::size_t k0 = 0; k0 < n; k0 += kChunk) {
    const std::size_t m = (n - k0 < kChunk) ? n - k0 : kChunk;
    real sn[3 * kChunk], cs[3 * kChunk];
    bool finite[kChunk];
    chunk_trig(km, theta + 3 * k0, m, sn, cs, finite);
    real pc[3 * kChunk];
    Status sc[kChunk];
    fk_chunk(g, m, cs, sn, finite, pc, sc);
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t k = k0 + j;
      Status s = sc[j];
      if (s == Status::ok) {
        FkWork w;
        for (int i = 0; i < 3; ++i) {
          w.s[i] = sn[3 * j + i];
          w.c[i] = cs[3 * j + i];
          w.C[i] = sphere_centre(g, i, w.c[i], w.s[i]);
        }
        s = use(k, Vec3(pc[3 * j], pc[3 * j + 1], pc[3 * j + 2]), w);
      }
      if (s != Status::ok) {
        fail(k);
        ++bad;
      }
      status[k] = s;
    }
  }
  return bad;
}

}  // namespace

std::size_t delta_fk_batch(const DeltaGeometry& g, const real* theta, real* p_D, Status* status, std::size_t n,
                           bool check_limits, const DeltaMathKernels* kernels) {
  const real pbound = passive_bound(g);
  return for_each_fk(
      g, theta, status, n, kernels,
      [&](std::size_t k, const Vec3& p, const FkWork&) {
        const Status s = check_limits ? fk_limits(g, p, load(theta + 3 * k), pbound) : Status::ok;
        if (s == Status::ok) store(p_D + 3 * k, p);
        return s;
      },
      [&](std::size_t k) { store(p_D + 3 * k, Vec3::Constant(kNaN)); });
}

std::size_t delta_jacobian_batch(const DeltaGeometry& g, const real* theta, real* J, Status* status, std::size_t n,
                                 bool inverse, const DeltaMathKernels* kernels) {
  return for_each_fk(
      g, theta, status, n, kernels,
      [&](std::size_t k, const Vec3& p, const FkWork& w) {
        DeltaJacobianParts parts;
        jacobian_parts_from(g, p, w, parts);
        Mat3 Jk;
        const Status s = inverse ? inverse_jacobian_from_parts(g, parts, Jk) : jacobian_from_parts(parts, Jk);
        if (s == Status::ok) Eigen::Map<Eigen::Matrix<real, 3, 3, Eigen::RowMajor>>(J + 9 * k) = Jk;
        return s;
      },
      [&](std::size_t k) {
        for (int q = 0; q < 9; ++q) J[9 * k + q] = kNaN;
      });
}

DeltaSingularity delta_singularity(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D) {
  const DeltaJacobianParts parts = delta_jacobian_parts(g, theta, p_D);
  // Singular values of J_p from the eigenvalues of J_p^T J_p (closed form, 3x3).
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(parts.Jp.transpose() * parts.Jp, Eigen::EigenvaluesOnly);
  const Vec3 ev = eig.eigenvalues().cwiseMax(real(0));  // ascending
  DeltaSingularity out;
  const real smin = std::sqrt(ev[0]);
  const real smax = std::sqrt(ev[2]);
  out.jp_sigma_min = smin / g.lower_arm;
  out.jp_condition = smin > 0 ? smax / smin : std::numeric_limits<real>::infinity();
  out.jq_min = parts.Jq.cwiseAbs().minCoeff() / (g.upper_arm * g.lower_arm);
  return out;
}

Status delta_joint_motion(const DeltaGeometry& g, const Vec3& p_D, const Vec3& v_D, const Vec3& a_D,
                          DeltaJointMotion& out, bool check_limits) {
  if (!v_D.allFinite() || !a_D.allFinite()) {
    out.theta.setConstant(kNaN);
    out.theta_dot.setConstant(kNaN);
    out.theta_ddot.setConstant(kNaN);
    return Status::invalid_input;
  }
  const Status st = delta_ik(g, p_D, out.theta, check_limits);
  if (st == Status::unreachable || st == Status::invalid_input) {
    out.theta_dot.setConstant(kNaN);
    out.theta_ddot.setConstant(kNaN);
    return st;
  }
  const real L = g.upper_arm;
  const real tol = singular_rcond() * L * g.lower_arm;
  for (int i = 0; i < 3; ++i) {
    real s, c;
    sin_cos(out.theta[i], s, c);
    const Vec3 si = p_D + from_arm_plane(i, g.platform_radius - g.base_radius - L * c, L * s);
    const Vec3 ei = from_arm_plane(i, -L * s, -L * c);
    const Vec3 e2i = from_arm_plane(i, -L * c, L * s);
    const real jq = si.dot(ei);
    if (!(std::fabs(jq) > tol)) {
      out.theta_dot.setConstant(kNaN);
      out.theta_ddot.setConstant(kNaN);
      return Status::singular;
    }
    const real td = si.dot(v_D) / jq;
    const Vec3 sdot = v_D - ei * td;
    out.theta_dot[i] = td;
    out.theta_ddot[i] = (si.dot(a_D) + sdot.squaredNorm() - si.dot(e2i) * td * td) / jq;
  }
  return st;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
