// Health monitor (see dq/health.hpp).
#include "dq/health.hpp"

#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

HealthParams reference_health_params() {
  return HealthParams{3, real(3.55), real(0.3), real(0.5), real(0.1), real(0.2)};
}

Status validate(const HealthParams& p) {
  if (p.cells < 1) return Status::invalid_input;
  const real pos[] = {p.v_land_cell, p.v_time, p.land_rate, p.arm_timeout, p.arm_error};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  return Status::ok;
}

void health_reset(HealthState& s) { s = HealthState{}; }

HealthOutput health_update(const HealthParams& p, HealthState& s, const HealthInput& in) {
  HealthOutput o;
  const real dt = (std::isfinite(in.dt) && in.dt > 0) ? in.dt : real(0);
  // battery: the loaded voltage, sustained (a thrust spike sags it briefly)
  if (std::isfinite(in.battery_V) && in.battery_V < p.cells * p.v_land_cell) s.low_v_time += dt;
  else s.low_v_time = 0;
  if (s.low_v_time >= p.v_time && !s.landing) {
    s.landing = true;
    s.land_W = in.pos_W.allFinite() ? in.pos_W : Vec3::Zero();
    s.flags |= kHealthBatteryLow;
  }
  // arm: silent (no reply) or stuck (not following)
  if (in.has_arm) {
    bool silent = false, stuck = false;
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(in.arm_angle[i])) silent = true;
      else if (std::isfinite(in.arm_cmd[i]) && std::fabs(in.arm_cmd[i] - in.arm_angle[i]) > p.arm_error) stuck = true;
    }
    s.arm_silent_time = silent ? s.arm_silent_time + dt : real(0);
    s.arm_stuck_time = stuck ? s.arm_stuck_time + dt : real(0);
    if (s.arm_silent_time >= p.arm_timeout) s.flags |= kHealthArmSilent;
    if (s.arm_stuck_time >= p.arm_timeout) s.flags |= kHealthArmStuck;
    if (!s.arm_frozen && (s.arm_silent_time >= p.arm_timeout || s.arm_stuck_time >= p.arm_timeout)) {
      s.arm_frozen = true;
      s.frozen_cmd = in.arm_cmd.allFinite() ? in.arm_cmd : Vec3::Zero();
    }
  }
  if (s.landing && !s.arm_frozen && in.arm_cmd.allFinite()) {  // no arm motion while landing
    s.arm_frozen = true;
    s.frozen_cmd = in.arm_cmd;
  }
  std::uint32_t now = 0;
  if (!(in.gyro_B.allFinite() && in.accel_B.allFinite())) now |= kHealthImuLost;
  s.flags |= now;
  if (s.landing) {
    now |= kHealthLanding;
    // z_sp = z_0 - land_rate t: a ramp the position loop follows, down to the floor
    o.landing = true;
    s.land_time += dt;
    o.land_sp_W = Vec3(s.land_W.x(), s.land_W.y(), s.land_W.z() - p.land_rate * s.land_time);
    o.land_vel_W = Vec3(0, 0, -p.land_rate);
  }
  if (s.arm_frozen) {
    now |= kHealthArmFrozen;
    o.arm_frozen = true;
    o.frozen_cmd = s.frozen_cmd;
  }
  o.flags = s.flags | now;
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
