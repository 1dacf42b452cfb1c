// One PID element with integrator anti-windup, derivative on a measured rate
// through a first-order filter, output limit, and every part kept as an output
// (Crazyflie pid.h habit). Used by the attitude (thesis 4.2) and position loops.
//
//   out = sat( kp e + ki x_I - kd x_D + ff ),   x_I = int e dt,
//   x_D' = (rate_meas - x_D) / tau_d           (derivative on measurement)
// Anti-windup: |ki x_I| <= i_limit always, and x_I stops integrating while the
// output is saturated in the direction the error pushes (conditional
// integration).
#pragma once

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct PidParams {
  real kp;         // proportional gain [out / err]
  real ki;         // integral gain [out / (err s)]
  real kd;         // derivative gain on the measured rate [out / (err/s)]
  real tau_d;      // derivative filter time constant [s] (> 0)
  real i_limit;    // bound on |ki x_I| [out]
  real out_limit;  // bound on |out| [out]
};

struct PidState {
  real integral = 0;  // x_I = int e dt [err s]
  real d_filt = 0;    // x_D, filtered measured rate [err/s]
  bool primed = false;  // d_filt initialised from the first sample
  // the filter's 1 - exp(-dt / tau_d) for the (dt, tau_d) it was last computed for: the
  // loops run at a fixed period, so the exponential is evaluated once, not every step
  real alpha_dt = 0, alpha_tau = 0, alpha = 0;
  // the integrator's bound i_limit / ki for the (ki, i_limit) it was last computed for
  real bound_ki = 0, bound_limit = 0, bound = 0;
};

struct PidOutput {
  real p = 0, i = 0, d = 0, ff = 0;  // the parts [out]
  real out = 0;                     // sat(p + i + d + ff) [out]
  bool saturated = false;           // output limit active
  bool i_clamped = false;           // integrator held or clipped this step
};

// invalid_input unless gains are finite and >= 0, tau_d > 0, limits > 0.
Status validate(const PidParams& p);

// One step of length dt: uses x_I at the start of the step (forward Euler,
// the form the L1 reference model of l1_adaptive.hpp assumes), updates x_D
// first (no extra delay), then integrates.
PidOutput pid_update(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt);
// The same written into o (every field), for a caller that keeps it (no copy per step).
void pid_update_into(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt, PidOutput& o);

// Init-time: the filter factor for steps of length dt and the integrator bound made now, as
// pid_update makes them on its first steps (the same expressions, so the same values), so
// that no step of a loop that runs at period dt evaluates the exponential. A step with
// another dt (or other gains) makes its own, as without this call.
void pid_prepare(const PidParams& p, PidState& s, real dt);

inline void pid_reset(PidState& s) { s = PidState{}; }

}  // namespace DQ_PRECISION_NS
}  // namespace dq
