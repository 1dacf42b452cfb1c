// Delta parallel manipulator kinematics (Haberfeld 2017, section 3.2).
//
// Conventions (docs/conventions.md). Base frame D: origin at the centre
// of the base plate, axes parallel to the body frame B, z up; the platform
// hangs below (p_D.z < 0). Arm i (i = 0, 1, 2 here; 1, 2, 3 in the thesis) sits
// at azimuth phi_i = -90, 30, 150 deg about +z from +x. Its actuated axis is
// horizontal, tangent to the base circle at base_radius. theta_i = 0 with the
// upper arm pointing radially outward and horizontal, positive downward:
//   elbow_i = Rz(phi_i) [R + L cos(theta_i), 0, -L sin(theta_i)]
// The lower link (length l) is a parallelogram, so the platform stays parallel
// to the base; it joins the elbow to the platform joint p + Rz(phi_i) [r, 0, 0].
// Inverse kinematics picks the knee-out branch.
//
// The thesis writes the loop closure in a rotated frame with a/b/c offsets and
// its printed E_i, F_i carry a stray cos/sin(theta_i) (eq. 3.2 vs 3.2.1); the
// equations here are re-derived in the arm's own frame and checked by tests.
#pragma once

#include <cstddef>

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct DeltaGeometry {
  real base_radius;      // R: base centre to actuated axis [m]
  real platform_radius;  // r: platform centre to platform joint [m]
  real upper_arm;        // L: actuated (upper) arm length [m]
  real lower_arm;        // l: parallelogram (lower link) length [m]
  real theta_min;        // actuated joint lower limit [rad]
  real theta_max;        // actuated joint upper limit [rad]
  real passive_max;      // passive joint travel, |swing| <= passive_max [rad]
};

// Arm azimuths phi_i [rad] and their cosines/sines.
constexpr real kDeltaAzimuth[3] = {-kPi / 2, kPi / 6, 5 * kPi / 6};
constexpr real kDeltaCos[3] = {real(0), real(0.86602540378443864676), real(-0.86602540378443864676)};
constexpr real kDeltaSin[3] = {real(-1), real(0.5), real(0.5)};

// Physical bounds on every length of a Delta geometry [m]: a millimetre to ten
// metres (below, the closed forms lose their digits to rounding; above, it is
// no longer an arm a multirotor carries).
constexpr real kDeltaLengthMin = real(1e-3);
constexpr real kDeltaLengthMax = real(10);

// invalid_input unless every length is finite and within [kDeltaLengthMin,
// kDeltaLengthMax], the limits are finite with theta_min < theta_max,
// 0 < passive_max <= pi/2, and the chains can close: the lower link reaches
// the platform joint from some elbow position
// (lower_arm > |base_radius - platform_radius| - upper_arm).
Status validate(const DeltaGeometry& g);

// Elbow position of arm i in D for joint angle theta_i.
Vec3 delta_elbow(const DeltaGeometry& g, int i, real theta_i);

// Inverse kinematics of one arm (eq. 3.2 re-derived, tangent half-angle
// solution), knee-out branch, no limit checks. Returns unreachable when the
// point is out of the arm's reach (theta left unchanged).
Status delta_ik_arm(const DeltaGeometry& g, int i, const Vec3& p_D, real& theta_i);

// Full inverse kinematics. With check_limits, a solution outside the actuated
// limits or passive travel returns joint_limit / passive_limit (theta still
// holds the solution). unreachable (theta NaN) when an arm cannot close its
// chain, or when the point lies above the plane of the sphere centres of its
// solution, i.e. in the other assembly mode (forward kinematics of those angles
// gives the mirror point below that plane). invalid_input (theta NaN) for a
// non-finite point.
Status delta_ik(const DeltaGeometry& g, const Vec3& p_D, Vec3& theta, bool check_limits = true);

// Forward kinematics: intersection of the three spheres (radius l) centred at
// elbow_i - Rz(phi_i)[r,0,0], the solution below the base. unreachable when
// the spheres do not meet, singular when their centres are collinear; p_D is
// NaN then. With check_limits the joint and passive limits are checked too.
Status delta_fk(const DeltaGeometry& g, const Vec3& theta, Vec3& p_D, bool check_limits = true);

// Passive-joint swing of each arm [rad]: the angle between lower link i and
// the plane its upper arm moves in (the plane normal to the hinge axis).
Vec3 delta_passive_angles(const DeltaGeometry& g, const Vec3& p_D);

// Limit check of a consistent (p, theta) pair.
Status delta_check_limits(const DeltaGeometry& g, const Vec3& p_D, const Vec3& theta);

// Rate relations, eq. 3.3-3.6 re-derived: differentiating |s_i|^2 = l^2 with
// s_i = p + Rz(phi_i)[r,0,0] - elbow_i gives J_p pdot = diag(J_q) thetadot with
// J_p row i = s_i^T and J_q_i = s_i . d(elbow_i)/d(theta_i).
struct DeltaJacobianParts {
  Mat3 Jp;  // [m]
  Vec3 Jq;  // diagonal of J_q [m^2/rad]
};
DeltaJacobianParts delta_jacobian_parts(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D);

// J = J_p^-1 J_q (eq. 3.6), pdot = J thetadot [m/rad]. singular when J_p is
// (numerically) singular; J is then NaN.
Status delta_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& J);
// J^-1 = J_q^-1 J_p, thetadot = J^-1 pdot [rad/m]. singular when a J_q_i vanishes.
Status delta_inverse_jacobian(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D, Mat3& Jinv);

// One joint configuration worked out once for what a controller evaluates there every
// step (the CTF: platform motion, dynamics, inertia cancellation), from one sine and one
// cosine per joint: FK, the Jacobian parts, det J_p and J_p^-1. J_p^-1 by cofactors: with
// rows s_0, s_1, s_2 its columns are (s_1 x s_2, s_2 x s_0, s_0 x s_1) / det J_p.
struct DeltaPose {
  Vec3 theta = Vec3::Zero();
  Vec3 cos_theta = Vec3::Zero(), sin_theta = Vec3::Zero();
  Vec3 p_D = Vec3::Zero();         // FK [m]
  DeltaJacobianParts parts{Mat3::Zero(), Vec3::Zero()};  // J_p rows s_i = p - C_i (the links), J_q
  real det_Jp = 0;                 // det J_p [m^3]
  Mat3 Jp_inv = Mat3::Zero();      // J_p^-1 [1/m] (not finite when det J_p = 0)
  Status jacobian = Status::ok;    // delta_jacobian's verdict here (singular: J_p near singular)
};
// delta_fk's status without limit checks; the rest of out is filled when ok.
Status delta_pose(const DeltaGeometry& g, const Vec3& theta, DeltaPose& out);
// J = J_p^-1 J_q at a pose (the status and value of delta_jacobian at its theta, p_D).
Status delta_jacobian(const DeltaPose& pose, Mat3& J);

// Singularity measures, dimensionless: J_p's smallest singular value over l and
// its condition number (type-2, "direct" singularity), and the smallest
// |J_q_i| / (L l) (type-1, "inverse" singularity: an arm stretched or folded).
struct DeltaSingularity {
  real jp_sigma_min;
  real jp_condition;
  real jq_min;
};
DeltaSingularity delta_singularity(const DeltaGeometry& g, const Vec3& theta, const Vec3& p_D);

// Joint angles, rates and accelerations along a platform trajectory (p, v, a)
// in D. Differentiating the loop closure twice:
//   theta_dot_i  = s_i.v / (s_i.e_i),        e_i = d elbow_i / d theta_i
//   theta_ddot_i = (s_i.a + |sdot_i|^2 - (s_i.e2_i) theta_dot_i^2) / (s_i.e_i)
// with sdot_i = v - e_i theta_dot_i and e2_i = d^2 elbow_i / d theta_i^2.
struct DeltaJointMotion {
  Vec3 theta, theta_dot, theta_ddot;
};
Status delta_joint_motion(const DeltaGeometry& g, const Vec3& p_D, const Vec3& v_D, const Vec3& a_D,
                          DeltaJointMotion& out, bool check_limits = true);

// Elementwise kernels the batch functions use for their transcendental
// functions, so that a host can hand in SIMD versions (the Python extension
// passes SLEEF's vectorised atan and sincos where the CPU has AVX2/AVX-512).
// nullptr means plain std:: loops (the microcontroller's path).
struct DeltaMathKernels {
  void (*atan)(real* x, std::size_t n);                            // in place
  void (*sincos)(const real* x, real* s, real* c, std::size_t n);  // s = sin x, c = cos x
};

// Batched forms over n points stored row-major ((n, 3) and (n, 3, 3) arrays):
// one status per point, failed rows NaN; return the number of failed points.
// Same math as the single-point functions; constants of the geometry are
// computed once per call, points go through the kernels in chunks. No heap.
std::size_t delta_ik_batch(const DeltaGeometry& g, const real* p_D, real* theta, Status* status, std::size_t n,
                           bool check_limits = true, const DeltaMathKernels* kernels = nullptr);
std::size_t delta_fk_batch(const DeltaGeometry& g, const real* theta, real* p_D, Status* status, std::size_t n,
                           bool check_limits = true, const DeltaMathKernels* kernels = nullptr);
// J (or J^-1 with inverse) at each joint vector, FK solved on the way.
std::size_t delta_jacobian_batch(const DeltaGeometry& g, const real* theta, real* J, Status* status, std::size_t n,
                                 bool inverse = false, const DeltaMathKernels* kernels = nullptr);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
