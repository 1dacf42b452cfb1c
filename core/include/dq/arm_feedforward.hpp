// Servo-aware, previewed arm feedforward: the parts the FlightController adds
// around the CTF (ctf.hpp) when the arm's reference is known ahead, when the
// servos' present positions are read back, and when the payload is unknown.
//
// Preview. The setpoint carries the arm's joint reference at t + H,
// H = servo_lead + preview_lead (Setpoints::theta_ahead; NaN: no preview, the
// controller behaves as without). The CTF's servo model is driven by it,
// latched at the servo bus rate like the real goals, so its state is the
// joints' motion preview_lead ahead of the servos' own, and the reaction torque
// it gives is T_arm(t + preview_lead): the rotor lag (a first-order lag tm,
// e^{tm s} ~ 1 + tm s, its inverse to first order) and the loop's sample delays
// are covered by evaluating the feedforward that far ahead. The servo goal
// itself is the preview delayed by preview_lead (a ring buffer), i.e. the
// reference servo_lead ahead, so that the servo's own lag (identified,
// docs/control.md) is taken out of the arm's path too.
//
// Servo-aware model. With servo feedback on, the CTF's servo model is the one
// identified on the plant's RX-24F (ArmFeedforwardParams::servo, step responses
// through the bus hold, deltaquad.control.servo_id), not the thesis-style guess of
// CtfParams::servo; the bus's sample-and-hold is the controller's own: its goals
// are refreshed at the servo rate and held, and the model sees the held goals.
//
// Servo feedback. The servos' present positions arrive over the bus at its rate
// with a latency (Sensors::theta_meas; NaN: none). The model's prediction of
// the same instant (its history, preview_lead + feedback_latency back) is
// compared with it and a per-joint offset is estimated by a first-order
// observer of bandwidth feedback_rate; the offset (static deflection, the
// compliance margin, quantisation) is added to the model's angles.
//
// Payload. The residual torque the controller applies beyond its model,
// -(u_b + u_a) (baseline and L1; at a quasi-static hover the airframe's net
// torque is zero), plus the model's own payload torque, is low-passed and
// fitted by recursive least squares to the static payload torque
//   tau_x = m phi_x + g_z (m c_y),   tau_y = m phi_y - g_z (m c_x),
//   phi = (mount_B + p_D) x g_B,
// unknowns m, m c_x, m c_y (the payload's offset c from the platform centre,
// in D = B axes; observable only as the platform moves, hence a tight prior).
// Updates only while quasi-static; m is clamped to [0, payload_max], the offset
// to |c| <= offset_max. The estimate is fed into the CTF model (payload_mass,
// payload_offset).
//
// Payload from the servos' load. Where the servos report their present load
// (Sensors::tau_load, the RX-24F's present-load register in N m) the mass comes
// from the arm's static model instead (delta_static_load):
//   tau_load = tau_arm(theta) + m s(theta),   s = -J(theta)^T g_D,
// g_D the gravity the arm feels, g_B - a_B (the airframe's kinematic acceleration
// taken out, so the estimate holds in a steady climb or turn as in a hover), at
// the present positions theta. Each bus reading gives the least-squares m of its
// three joints, s.(tau_load - tau_arm) / s.s; numerator and denominator are
// low-passed (time constant payload_tau) while the joints (the CTF's servo model)
// and the airframe turn slower than load_rate (the model is static: the arm's and
// the servo rotors' inertia are not in it; a planned move and a fast swing are
// left out, the end-effector hold's small corrections and the compliance
// controller's chatter average out in the low-pass) and the ratio,
// clamped to [0, payload_max], is the estimate. The offset is not observable from
// the loads (delta_static_load): it stays 0.
#pragma once

#include "dq/servo_model.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct ArmFeedforwardParams {
  ServoParams servo;      // the identified servo model, used with servo feedback (else CtfParams::servo)
  real preview_lead;      // the feedforward is evaluated this far ahead of the servos [s]
  real servo_lead;        // the servo goal leads the reference by this much [s]
  real feedback_latency;  // age of a present-position reading when it arrives [s]
  real feedback_rate;     // bandwidth of the offset observer [1/s]
  real offset_max;        // |joint offset| bound [rad]
  real payload_max;       // upper bound of the payload estimate [kg]
  real payload_tau;       // low-pass of the residual torque [s]
  real payload_forget;    // RLS forgetting time constant [s]
  real payload_sigma_m;   // prior std of m [kg]
  real payload_sigma_mc;  // prior std of m c_x, m c_y [kg m]
  real payload_offset_max;  // |c| bound [m]
  real static_rate;       // quasi-static: |model joint rate| and |body rate| below this [rad/s]
  real load_rate;         // the load estimate's gate: the same rates below this [rad/s]
};

// The reference vehicle's load_rate (reference_flight_controller_params; the C interface's
// dq_params_t does not carry it) [rad/s].
constexpr real kReferenceLoadRate = real(0.5);

Status validate(const ArmFeedforwardParams& p);

// Fixed ring buffer of the last kRing samples of a Vec3 (no heap).
constexpr int kRing = 64;
struct Vec3Ring {
  Vec3 v[kRing];
  int head = -1, count = 0;
  void push(const Vec3& x) {
    head = (head + 1) % kRing;
    v[head] = x;
    if (count < kRing) ++count;
  }
  // The sample k pushes ago (0: the newest), clamped to the oldest held.
  const Vec3& ago(int k) const {
    if (k >= count) k = count - 1;
    if (k < 0) k = 0;
    return v[(head - k + kRing) % kRing];
  }
  bool empty() const { return count == 0; }
};

struct PayloadEstimate {
  real mass = 0;                  // [kg]
  Vec3 offset_D = Vec3::Zero();   // [m]
};

struct PayloadEstimatorState {
  Vec3 theta = Vec3::Zero();    // [m, m c_x, m c_y]
  Mat3 P = Mat3::Zero();
  Vec2 y_f = Vec2::Zero();      // low-passed residual + model payload torque (x, y) [N m]
  Vec3 phi_f = Vec3::Zero();    // low-passed regressor (phi_x, phi_y, g_z)
  real static_time = 0;         // how long quasi-static [s]
  bool primed = false;
  real samples = 0;             // updates taken
};

// residual_B: -(u_b + u_a) [N m]; model_payload_B: the payload torque the CTF model
// currently includes [N m]; r_B: platform centre from the CoM, in B [m]; g_B [m/s^2].
// Returns the estimate (always finite, mass in [0, payload_max]).
PayloadEstimate payload_estimate_update(const ArmFeedforwardParams& p, PayloadEstimatorState& s,
                                        const Vec3& residual_B, const Vec3& model_payload_B, const Vec3& r_B,
                                        const Vec3& g_B, bool quasi_static, real dt);
void payload_estimate_reset(const ArmFeedforwardParams& p, PayloadEstimatorState& s);

struct PayloadLoadState {
  real num = 0, den = 0;  // low-passed s.(tau_load - tau_arm) [N^2 m^2 / kg] and s.s [N^2 m^2 / kg^2]
  real mass = 0;          // the estimate [kg]
  real samples = 0;       // readings taken
};

// tau_load: the servos' present load [N m]; tau_arm, s: delta_static_load at the present
// positions; slow: the joints and the airframe turn slower than load_rate; dt: time since
// the last reading [s]. A reading with a non-finite value, or taken while not slow, leaves the
// estimate as it is. Returns the estimate (finite, in [0, payload_max]).
real payload_load_update(const ArmFeedforwardParams& p, PayloadLoadState& s, const Vec3& tau_load,
                         const Vec3& tau_arm, const Vec3& s_reg, bool slow, real dt);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
