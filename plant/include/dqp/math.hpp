// Small 3-vector / quaternion helpers of the plant (double, no allocation).
// Quaternions are (w, x, y, z), MuJoCo's order; q maps body to world.
#pragma once

#include <cmath>

namespace dqp {

struct V3 {
  double x = 0, y = 0, z = 0;
  double& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double norm(V3 a) { return std::sqrt(dot(a, a)); }
inline V3 v3(const double* p) { return {p[0], p[1], p[2]}; }
inline void store(V3 a, double* p) { p[0] = a.x; p[1] = a.y; p[2] = a.z; }

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};
inline Quat qmul(Quat a, Quat b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
inline Quat qconj(Quat a) { return {a.w, -a.x, -a.y, -a.z}; }
inline Quat qnormalized(Quat a) {
  const double n = std::sqrt(a.w * a.w + a.x * a.x + a.y * a.y + a.z * a.z);
  return {a.w / n, a.x / n, a.y / n, a.z / n};
}
// exp of a rotation vector r [rad]: the quaternion of a rotation by |r| about r.
inline Quat qexp(V3 r) {
  const double a = norm(r);
  if (a < 1e-12) return qnormalized({1.0, 0.5 * r.x, 0.5 * r.y, 0.5 * r.z});
  const double s = std::sin(0.5 * a) / a;
  return {std::cos(0.5 * a), s * r.x, s * r.y, s * r.z};
}
// Rotation vector of a unit quaternion (shortest way).
inline V3 qlog(Quat q) {
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};
  const V3 v{q.x, q.y, q.z};
  const double s = norm(v);
  if (s < 1e-12) return 2.0 * v;
  return (2.0 * std::atan2(s, q.w) / s) * v;
}
// v_W = R(q) v_B
inline V3 rotate(Quat q, V3 v) {
  const V3 u{q.x, q.y, q.z};
  const V3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}
inline V3 rotate_inv(Quat q, V3 v) { return rotate(qconj(q), v); }
inline Quat q4(const double* p) { return {p[0], p[1], p[2], p[3]}; }
inline void store(Quat q, double* p) { p[0] = q.w; p[1] = q.x; p[2] = q.y; p[3] = q.z; }

}  // namespace dqp
