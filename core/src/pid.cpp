#include "dq/pid.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

DQ_COLD Status validate(const PidParams& p) {
  const real nonneg[] = {p.kp, p.ki, p.kd};
  for (real v : nonneg)
    if (!std::isfinite(v) || v < 0) return Status::invalid_input;
  const real pos[] = {p.tau_d, p.i_limit, p.out_limit};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  return Status::ok;
}

namespace {
inline real clampr(real v, real lim) { return v > lim ? lim : (v < -lim ? -lim : v); }

// The step with the filter factor and the integrator bound cached in s.
inline void pid_step(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt, PidOutput& o) {
  o.i_clamped = false;
  // x_D' = (rate_meas - x_D)/tau_d, exact for a rate held over dt
  if (!s.primed) {
    s.d_filt = rate_meas;
    s.primed = true;
  } else {
    s.d_filt += s.alpha * (rate_meas - s.d_filt);
  }
  o.p = p.kp * error;
  o.i = p.ki * s.integral;
  // D on measurement: -kd x_D (no derivative kick on a command step)
  o.d = -p.kd * s.d_filt;
  o.ff = ff;
  const real raw = o.p + o.i + o.d + o.ff;
  o.out = clampr(raw, p.out_limit);
  o.saturated = o.out != raw;
  // conditional integration: hold x_I while saturated and e pushes further
  const bool winding = o.saturated && ((raw > 0) == (error > 0)) && error != 0;
  if (winding) {
    o.i_clamped = true;
  } else if (p.ki > 0) {
    // x_I(k+1) = x_I(k) + e dt, with |ki x_I| <= i_limit
    const real next = s.integral + error * dt;
    s.integral = clampr(next, s.bound);
    o.i_clamped = s.integral != next;
  }
}

// The cached factors for (dt, tau_d) and (ki, i_limit).
inline void make_alpha(const PidParams& p, PidState& s, real dt) {
  s.alpha = real(1) - std::exp(-dt / p.tau_d);
  s.alpha_dt = dt;
  s.alpha_tau = p.tau_d;
}
inline void make_bound(const PidParams& p, PidState& s) {
  if (p.ki > 0) s.bound = p.i_limit / p.ki;
  s.bound_ki = p.ki;
  s.bound_limit = p.i_limit;
}

// A new (dt, tau_d) or (ki, i_limit): the filter factor 1 - exp(-dt / tau_d) and the bound
// i_limit / ki made again, then the step. Out of line (and reached by a tail call), so the
// step's own path saves no registers for the library calls.
DQ_COLD __attribute__((noinline)) void pid_refresh(const PidParams& p, PidState& s, real error, real rate_meas,
                                                   real ff, real dt, PidOutput& o) {
  if (s.primed && !(dt == s.alpha_dt && p.tau_d == s.alpha_tau)) make_alpha(p, s, dt);  // (the first step needs none)
  make_bound(p, s);
  pid_step(p, s, error, rate_meas, ff, dt, o);
}
}  // namespace

DQ_COLD void pid_prepare(const PidParams& p, PidState& s, real dt) {
  if (!(std::isfinite(dt) && dt > 0)) return;
  make_alpha(p, s, dt);
  make_bound(p, s);
}

void pid_update_into(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt, PidOutput& o) {
  if ((s.primed && !(dt == s.alpha_dt && p.tau_d == s.alpha_tau)) || !(p.ki == s.bound_ki && p.i_limit == s.bound_limit))
    return pid_refresh(p, s, error, rate_meas, ff, dt, o);
  pid_step(p, s, error, rate_meas, ff, dt, o);
}

PidOutput pid_update(const PidParams& p, PidState& s, real error, real rate_meas, real ff, real dt) {
  PidOutput o;
  pid_update_into(p, s, error, rate_meas, ff, dt, o);
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
