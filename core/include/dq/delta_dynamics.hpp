// Delta manipulator dynamics (Haberfeld 2017, section 3.3): actuator torques
// (eq. 3.7-3.8), the reaction wrench on the airframe (eq. 3.9 and the full
// mechanics), inertia cancellation (eq. 3.10). Derivations: docs/dynamics.md.
//
// Bodies. Upper arm i: rotates about its hinge axis u_i = Rz(phi_i) e_y through
// B_i = Rz(phi_i)[R,0,0]; mass m1, centre of mass at l1c along the arm, inertia I1
// about the hinge axis (the arm is symmetric about its plane of motion, so u_i is
// a principal axis at the hinge). Lower link i (one whole parallelogram): both
// rods have the same velocity field, so the pair moves like one thin rod of the
// whole mass m2 from the elbow E_i to the platform joint P_i, centre halfway,
// transverse inertia I2 about its centre, no spin about its axis; its angular
// velocity is w_i = s_i x sdot_i / l^2 with s_i = P_i - E_i. Platform and payload:
// translate only (the parallelograms keep them parallel to the base).
//
// Newton-Euler of every body, unknowns solved as two 3x3 systems:
//   rod i about E_i:  s_i x f_Pi = I2 wdot_i + s_i/2 x m2 (a_ci - g)   -> f_Pi = T_i s^_i + f_perp_i
//   platform forces:  sum_i T_i s^_i = -M (a - g) - sum_i f_perp_i      -> T (rod tensions)
//   platform moments: sum_i kappa_i w^_i = sum_i (P_i - c_p) x f_Pi, w^_i = u_i x s^_i
//                     -> kappa (the couples the parallelograms carry, as antiparallel
//                        rod forces, from the upper arms to the platform)
//   upper arm i about u_i: tau_i = I1 thetaddot_i + u_i.[(E_i - B_i) x f_Ei] - u_i.[(c1_i - B_i) x m1 g]
//                          with f_Ei = m2 (a_ci - g) - f_Pi (elbow -> rod force)
// Base wrench = minus what the three hinges and servo stators pass to the base:
//   force_D  = sum_i [ -m1 (a1_i - g) - f_Ei ]
//   torque_D = sum_i [ B_i x force_i + (E_i - B_i) x (-f_Ei) - kappa_i w^_i
//                      + (c1_i - B_i) x m1 g - I1 thetaddot_i u_i ]
// which equals minus the rate of change of the arm's momentum plus its weight.
//
// By momentum (delta_base_wrench; the CTF's wrench): summed over the bodies the joint
// forces cancel, so the same wrench is, with H_O the angular momentum about the D origin,
//   force_D  = sum_b m_b (g - a_b)
//   torque_D = sum_b c_b x m_b g - dH_O/dt
// per arm: upper arm (fixed hinge axis u_i through B_i, principal there)
//   dH_O/dt = B_i x m1 a1_i + I1 thetaddot_i u_i,  a1_i = (l1c/L) Edd_i,
//   c1_i x m1 g - B_i x m1 a1_i = B_i x m1 (g - a1_i) + m1 (l1c/L) (E_i - B_i) x g;
// rod: m2 at (E_i + P_i)/2, a2_i = (Edd_i + a)/2, dH_c/dt = I2 wdot_i = I2 s_i x sddot_i / l^2;
// platform group: M at c_p = p + c_off, translating (a). No 3x3 solve: the tensions and
// couples are not needed for the wrench. As computed, the weights' moments are one cross
// product S x g (S = sum_b m_b c_b) and the terms in the platform's acceleration one more
// (delta_dynamics.cpp, wrench_at). The tests check both routes agree to 1e-12 of
// the wrench's scale (double) and the momentum route against finite differences of the
// momentum along a trajectory.
//
// Variants (docs/dynamics.md, "Model variants"):
//  full   - the above.
//  lumped - thesis table 3.1 lumping: half of each link's mass at the elbow (riding
//           on the upper arm), half on the platform, massless rods; same mechanics.
//           Exact for the force and in statics; misses the links' rotational inertia.
//  thesis - eq. 3.7/3.8 torques (= lumped torques) and eq. 3.9's base torque, the
//           reaction of the actuator torques alone, -sum_i tau_i u_i (no z part);
//           force as lumped. Drops the hinge bearing moments, the forces' lever arms
//           about the base origin and the parallelogram couples. Its torques by
//           virtual work (delta_lumped_torques: massless rods do no work),
//           tau_i = I1 thetaddot_i - m1 (l1c/L) (g . e_i) + (J^T M (a - g))_i.
#pragma once

#include <cstdint>

#include "dq/delta_kinematics.hpp"
#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

// Mass properties of the moving parts (thesis table 3.1). SI units.
struct DeltaInertia {
  real upper_arm_mass;      // m1 [kg]
  real upper_arm_com;       // l1c: CoM distance from the actuated axis [m]
  real upper_arm_inertia;   // I1: about the actuated axis [kg m^2]
  real lower_link_mass;     // whole parallelogram (thesis m2 = half of it) [kg]
  real lower_link_inertia;  // transverse, about the link centre [kg m^2]
  real platform_mass;       // mp [kg]
  real payload_mass;        // [kg]
  Vec3 payload_offset;      // payload CoM from the platform centre, D axes [m]
};

// invalid_input unless masses are finite and positive (payload >= 0), l1c > 0,
// I1 >= m1 l1c^2, I2 >= 0 and the offset finite.
Status validate(const DeltaInertia& m);

enum class DeltaModel : std::uint8_t { full = 0, lumped = 1, thesis = 2 };

struct DeltaDynamics {
  Vec3 tau;          // actuator torques [N m], positive along +theta (eq. 3.7)
  Vec3 force_D;      // force of the arm on the base, D axes [N] (weight included)
  Vec3 torque_D;     // torque of the arm on the base about the D origin [N m]
  Vec3 rod_tension;  // T_i, force of the platform on rod i along s^_i [N] (> 0: tension)
  Vec3 couple;       // kappa_i, parallelogram couple about u_i x s^_i on the platform [N m]
  DeltaJointMotion joints;
};

// Dynamics along a platform trajectory (p, v, a) in D with gravity g_D in D
// (the airframe's tilt; (0,0,-9.81) when level; non-inertial effects of a moving
// airframe enter as an extra -a_D of the base in g_D). Status of the kinematics
// (joint_limit / passive_limit still fill the outputs), or singular when the rod
// directions or the couple axes are (nearly) coplanar; invalid_input for
// non-finite inputs and for finite ones whose wrench overflows; outputs are NaN
// on unreachable / invalid_input / singular.
Status delta_dynamics(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D, const Vec3& v_D,
                      const Vec3& a_D, const Vec3& gravity_D, DeltaModel model, DeltaDynamics& out,
                      bool check_limits = true);

// The same at a joint motion already known: the joint angles solved into a pose
// (delta_pose: FK, J_p^-1, their sines and cosines), their rates and accelerations, and
// the platform's acceleration a_D that goes with them (delta_platform_motion). No inverse
// kinematics; out.joints holds the given motion. singular also where delta_joint_motion
// finds it (an arm stretched or folded, |J_q_i| ~ 0).
Status delta_dynamics(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose, const Vec3& theta_dot,
                      const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, DeltaModel model,
                      DeltaDynamics& out);

// The base wrench of delta_dynamics at a pose (force_D, torque_D; the same variants) by
// momentum, without the internal forces: weight minus the rate of change of the arm's
// momentum (see the top of this file and docs/dynamics.md, "Base wrench by momentum").
// Status and NaN outputs as delta_dynamics at a pose: invalid_input for non-finite inputs
// or an inertia validate rejects, singular where its Newton-Euler is (J_q_i ~ 0, rod
// directions or couple axes coplanar), invalid_input when the wrench overflows.
Status delta_base_wrench(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose, const Vec3& theta_dot,
                         const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, DeltaModel model,
                         Vec3& force_D, Vec3& torque_D);
// The same without the input checks, for a caller whose m passed validate and whose
// theta_dot, theta_ddot, a_D are finite (the CTF: its parameters are checked once, by
// validate(CtfParams)). A non-finite gravity_D still gives invalid_input (every mass is
// > 0, so it reaches the force).
Status delta_base_wrench_unchecked(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose,
                                   const Vec3& theta_dot, const Vec3& theta_ddot, const Vec3& a_D,
                                   const Vec3& gravity_D, DeltaModel model, Vec3& force_D, Vec3& torque_D);

// The actuator torques of the lumped and thesis variants (delta_dynamics' tau for them) at a
// pose by virtual work: with massless rods the rod forces do no work on the closed chains, so
//   tau_i = I1' thetaddot_i - (m1' l1c'/L) (g_D . e_i) + (J^T M' (a_D - g_D))_i
// with the lumped bodies (primes: m1' = m1 + m2/2 with its CoM and I1' moved accordingly,
// M' = mp + m_payload + 3 m2/2), e_i = d elbow_i / d theta_i, J = J_p^-1 J_q. Status and NaN
// outputs as delta_base_wrench.
Status delta_lumped_torques(const DeltaGeometry& g, const DeltaInertia& m, const DeltaPose& pose,
                            const Vec3& theta_ddot, const Vec3& a_D, const Vec3& gravity_D, Vec3& tau);

// Wrench about the D origin transferred to the vehicle's centre of mass, body
// frame: D axes are parallel to B (docs/conventions.md), r_BD is D's origin in B.
//   force_B = force_D,  torque_B = torque_D + r_BD x force_D
void delta_wrench_to_body(const Vec3& force_D, const Vec3& torque_D, const Vec3& r_BD, Vec3& force_B,
                          Vec3& torque_B);

// First moment of the arm's moving parts about the D origin, D axes [kg m]:
//   sum_i [m1 (b_i + l1c/L (e_i - b_i)) + m2 (e_i + p + Rz(phi_i)[r,0,0]) / 2] + mp p + m_pl (p + offset)
// with b_i = Rz(phi_i)[R,0,0] the actuated axis, e_i the elbow, p = fk(theta) the platform
// (the upper arm's CoM on its axis line, the parallelogram's at its middle). Divided by the
// vehicle's mass it is the arm's share of the vehicle's centre of mass. Status of the forward
// kinematics; NaN when it fails.
Status delta_moving_first_moment(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& theta, Vec3& moment_D);

// The servos' static load at a pose, split into the arm's own part and the part per
// kilogram of payload (docs/dynamics.md, "Static load"): with no joint motion the
// actuator torques are linear in the payload mass,
//   tau(theta; m) = tau_arm(theta) + m s(theta),   s = -J(theta)^T g_D,
// tau_arm = delta_dynamics' torques at rest with the payload taken out of m (virtual work:
// the payload's weight m g_D on the platform, pdot = J thetadot). At rest the lumped bodies
// are exact for every variant, so tau_arm is delta_lumped_torques' at rest, whatever model. g_D is the gravity the
// arm feels in D (the airframe's tilt and, in an accelerating airframe, minus its
// acceleration). The payload's offset from the platform centre is absent: the platform
// only translates, its moment goes to the parallelograms as couples about u_i x s^_i,
// perpendicular to every hinge axis u_i, so no servo feels it. Status of delta_pose /
// delta_jacobian / delta_lumped_torques (delta_dynamics' at rest); outputs NaN unless ok.
Status delta_static_load(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& theta, const Vec3& gravity_D,
                         DeltaModel model, Vec3& tau_arm, Vec3& s);

// Inertia cancellation, eq. 3.10: tau_I = J^T F_I, F_I = (mp + m_payload) a_D,
// a_D = R_WB^T a_W the platform's acceleration in the world frame expressed in D.
Status delta_inertia_cancellation(const DeltaGeometry& g, const DeltaInertia& m, const Vec3& p_D,
                                  const Vec3& a_W, const Mat3& R_WB, Vec3& tau_I, bool check_limits = true);
// The same at a pose (delta_pose) with the platform's acceleration already in D, a_D:
// tau_I = J^T (mp + m_payload) a_D; singular where delta_jacobian is.
Status delta_inertia_cancellation(const DeltaInertia& m, const DeltaPose& pose, const Vec3& a_D, Vec3& tau_I);
// The same without the input checks, for a caller whose m passed validate and whose a_D is
// finite (the CTF, its parameters checked by validate(CtfParams)).
Status delta_inertia_cancellation_unchecked(const DeltaInertia& m, const DeltaPose& pose, const Vec3& a_D,
                                            Vec3& tau_I);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
