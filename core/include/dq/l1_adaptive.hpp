// L1 adaptive augmentation of one attitude axis (Haberfeld 2017, 4.3), with
// the piecewise-constant adaptation law of Hovakimyan & Cao (the thesis' [17]).
//
// Reference model: the baseline loop of attitude_control.hpp as implemented,
// linearised per axis, plus the rotor-speed lag (QuadParams::motor_tau), which
// carries the torque command to the airframe. State (units in brackets)
//   x = [phi rad, w rad/s, tau N m, x_I1 rad, x_I2 rad s, x_D rad/s]
//   phi' = w,  J0 w' = tau,  motor_tau tau' = u_b + u_a + sigma_1 - tau,
//   u_b  = kP1 (w_c - w) + kI1 x_I1,  w_c = kP2 (r - phi) + kI2 x_I2 - kD x_D,
//   x_I1' = w_c - w,  x_I2' = r - phi,  tau_d x_D' = w - x_D
// so x' = A_m x + B_r r + B_m (u_a + sigma_1) + B_um sigma_2 (eq. 4.1), with
//   B_m = e_tau / motor_tau, B_r = [0, 0, kP1 kP2 / motor_tau, kP2, 1, 0]^T,
//   B_um an orthonormal complement of B_m (6x5), y = C_m x = phi.
// (The thesis' printed A_m is for its own 4-state loop without the motor,
// and its (2,2) entry lacks the -kP1/J0 of the rate P-term; docs/control.md.)
// tau is not measured: it is the controller's own motor model driven by the
// commanded u_b + u_a, like the integrator states. A torque disturbance on
// the airframe (payload, arm residual) enters at w, i.e. through B_um: its
// matched equivalent H1^-1 H2 carries the motor-lag lead (4.3.3).
//
// Predictor (4.3.1), exact over one period T_s with held inputs:
//   xh(k+1) = e^{A_m Ts} xh + Phi (B_r r + B_m (u_a + s1) + B_um s2),  Phi = int_0^Ts e^{A_m t} dt
// Adaptation (4.2; the thesis calls Phi "Phi^-1"):
//   [s1; s2] = -[B_m B_um]^-1 Phi^-1 e^{A_m Ts} (xh - x)
// which drives the prediction error to zero in one step: Phi (B_m s1 + B_um s2) =
// -e^{A_m Ts} (xh - x), so the update is evaluated in the equal, shorter form
//   xh(k+1) = e^{A_m Ts} x + Phi B_r r + Phi B_m u_a.
// Control law (4.3.3): u_a = -C(s) s1 - C(s) H1^-1(s) H2(s) s2, with
//   C(s) = omega_c^2 / (s + omega_c)^2 (DC gain 1, strictly proper).
// H1 = C_m (sI - A_m)^-1 B_m has a double zero at the origin (the two
// integrators): H1^-1 H2_j keeps the origin zeros H2_j shares with H1 exact
// and replaces the remaining ones by (s + leak) (H1 is not minimum phase at
// s = 0, against the theory's assumption; the baseline integrators cover DC).
// The two filters run in cascade form (l1_design): each is a chain of first-order
// sections with its discrete poles on the diagonal of F, ones below it and the output the
// last state, y = z[n-1] (+ Du . u), and F T = T F_dense, G = T G_dense for the
// observable-form ZOH realisation (T's rows: H, H (F_dense - z_k I), ...), so the transfer
// function is the same; the step then costs n multiplies for F instead of n^2, and a
// double pole stays a double pole in float. A design in any other form (cascade false)
// runs the dense update.
// All matrices are computed once by l1_design (in double). A build without
// double precision (the microcontroller's, DQ_NO_DOUBLE) has no l1_design: it
// takes the design computed on the ground and checks it (validate).
#pragma once

#include "dq/attitude_control.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

using Vec5 = Eigen::Matrix<real, 5, 1>;
using Vec6 = Eigen::Matrix<real, 6, 1>;
using Mat2 = Eigen::Matrix<real, 2, 2>;
using Mat5 = Eigen::Matrix<real, 5, 5>;
using Mat6 = Eigen::Matrix<real, 6, 6>;
using Mat65 = Eigen::Matrix<real, 6, 5>;

constexpr int kL1States = 6;

struct L1Params {
  real omega_c;  // C(s) bandwidth [rad/s]
  real leak;     // replaces the unshared origin zeros of H1 in H1^-1 H2 [rad/s]
  real u_limit;  // |u_a| bound [N m]
  real Ts;       // adaptation and sampling period [s] (the attitude loop's dt)
};

// The axis the augmentation is designed for.
struct L1Plant {
  real inertia;    // J0 about the axis, arm at rest included [kg m^2]
  real motor_tau;  // rotor-speed time constant [s]
};

// The matrices the update reads come first: within 1020 bytes of the struct's start, which
// a VLDR reaches from one base register (the M4's offset range), so the update loads each
// coefficient with one instruction.
struct L1Design {
  Mat6 K;                // -[B_m B_um]^-1 Phi^-1 e^{A_m Ts}: [s1; s2] = K x_tilde
  Mat6 eAT;              // e^{A_m Ts}
  Vec6 PhiBr, PhiBm;
  Mat2 Fc;  Vec2 Gc;  Vec2 Hc;     // C(s), ZOH: z+ = Fc z + Gc u, y = Hc . z+
  Mat5 Fu;  Mat5 Gu;  Vec5 Hu;  Vec5 Du;  // C H1^-1 H2 (5 inputs): y = Hu . z+ + Du . s2
  real motor_alpha;      // 1 - exp(-Ts / motor_tau)
  real Ts;
  real u_limit;
  bool cascade = false;  // Fc, Fu lower bidiagonal with unit subdiagonal, Hc, Hu the last unit vector,
                         // Du zero past its first entry (only phi's channel is biproper)
  int origin_zeros[5];   // zeros at s = 0 of H2_j shared with H1 (0..2)
  // the design's own (not read by the update)
  Mat6 Am;
  Vec6 Bm, Br;
  Mat65 Bum;
  Mat6 Phi;              // int_0^Ts e^{A_m t} dt
  Mat65 PhiBum;
};

struct L1State {
  Vec6 x_hat = Vec6::Zero();
  real tau_model = 0;  // the motor-model torque (state 3 of x) [N m]
  Vec2 zc = Vec2::Zero();
  Vec5 zu = Vec5::Zero();
  bool primed = false;
};

// Measured part of x (tau comes from the block's own motor model).
struct L1Input {
  real r;     // attitude command [rad]
  real phi;   // attitude [rad]
  real w;     // body rate [rad/s]
  real x_I1;  // rate-loop integrator state [rad]
  real x_I2;  // attitude-loop integrator state [rad s]
  real x_D;   // filtered rate of the attitude D term [rad/s]
};

struct L1Output {
  real u_a = 0;          // augmentation torque [N m]
  real u_matched = 0;    // -C(s) s1 [N m]
  real u_unmatched = 0;  // -C H1^-1 H2 s2 [N m]
  real sigma_m = 0;      // s1 [N m]
  Vec5 sigma_um = Vec5::Zero();
  Vec6 x_tilde = Vec6::Zero();
  bool limited = false;
};

// A_m, B_m, B_r from the gains the axis actually runs. invalid_input for
// non-physical inputs, singular if A_m is not Hurwitz or H1 lacks the
// expected structure.
#if !defined(DQ_NO_DOUBLE)
// cascade false: the filters in the observable-form ZOH realisation they are derived in
// (dense F; the same transfer functions, for comparison).
Status l1_design(const L1Params& p, const L1Plant& plant, const AttitudeAxisParams& gains, L1Design& d,
                 bool cascade = true);
#endif

// A design made elsewhere, checked before use: invalid_input unless every
// matrix the update uses is finite, 0 < motor_alpha < 1, and Ts and u_limit
// equal p's (relative 1e-6: a design made in double and stored in float).
Status validate(const L1Design& d, const L1Params& p);

// Sets d.cascade from the matrices (exact zeros and ones of the cascade form): a design
// loaded from elsewhere runs the cascade update when it has that form.
void l1_detect_form(L1Design& d);

// x = [phi, w, tau_model, x_I1, x_I2, x_D] from the input and the state.
Vec6 l1_measured_state(const L1State& s, const L1Input& in);

// One period: adaptation from x_tilde(k), u_a(k), predictor to k+1.
L1Output l1_update(const L1Design& d, L1State& s, const L1Input& in);
// The same written into o (every field), for a caller that keeps it (no copy per step).
void l1_update_into(const L1Design& d, L1State& s, const L1Input& in, L1Output& o);

// After the torque command of this period is known (u_b + u_a, as sent to
// the mixer), advance the motor model.
void l1_commit(const L1Design& d, L1State& s, real u_total);

inline void l1_reset(L1State& s) { s = L1State{}; }

// DC gain of the discrete C(s) realisation (1 by design).
real l1_filter_dc_gain(const L1Design& d);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
