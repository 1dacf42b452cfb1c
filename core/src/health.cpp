// Health monitor (see dq/health.hpp).
#include "dq/health.hpp"

#include <algorithm>
#include <cmath>

namespace dq {
inline namespace DQ_PRECISION_NS {

HealthParams reference_health_params() {
  return HealthParams{3, real(3.55), real(0.3), real(0.5), real(0.1), real(0.2), 20, 10, real(2.0), real(0.5), real(1.0)};
}

DQ_COLD Status validate(const HealthParams& p) {
  if (p.cells < 1 || p.imu_stuck_samples < 2 || p.link_lost_periods < 1) return Status::invalid_input;
  const real pos[] = {p.v_land_cell, p.v_time, p.land_rate, p.arm_timeout, p.arm_error, p.hold_land_time,
                    p.rejoin_speed, p.rejoin_rate};
  for (real v : pos)
    if (!std::isfinite(v) || !(v > 0)) return Status::invalid_input;
  return Status::ok;
}

void health_reset(HealthState& s) { s = HealthState{}; }

namespace {

bool monitored(real period) { return std::isfinite(period) && period > 0; }

// Time since `count` last changed; false while it is not monitored.
bool link_lost(const HealthParams& p, real period, real count, real dt, real& seen, real& stale) {
  if (!monitored(period) || !std::isfinite(count)) {
    stale = 0;
    return false;
  }
  if (count != seen) {
    seen = count;
    stale = 0;
  } else {
    stale += dt;
  }
  return stale >= real(p.link_lost_periods) * period * real(0.999);  // margin: a float sum of dt
}

}  // namespace

HealthOutput health_update(const HealthParams& p, HealthState& s, const HealthInput& in) {
  HealthOutput o;
  const real dt = (std::isfinite(in.dt) && in.dt > 0) ? in.dt : real(0);
  // the last finite position estimate: where a hold or a landing goes when neither this
  // period's setpoint nor its estimate is finite (the origin, the estimator's start, before any)
  if (in.pos_W.allFinite()) s.last_pos_W = in.pos_W;
  // battery: the loaded voltage, sustained (a thrust spike sags it briefly)
  if (std::isfinite(in.battery_V) && in.battery_V < p.cells * p.v_land_cell) s.low_v_time += dt;
  else s.low_v_time = 0;
  if (s.low_v_time >= p.v_time && !s.landing) {
    s.landing = true;
    s.land_W = s.last_pos_W;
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
    if (!s.arm_fault && (s.arm_silent_time >= p.arm_timeout || s.arm_stuck_time >= p.arm_timeout)) {
      s.arm_fault = true;
      s.arm_frozen = true;
      s.frozen_cmd = in.arm_cmd.allFinite() ? in.arm_cmd : Vec3::Zero();
    }
  }
  if (s.landing && !s.arm_frozen && in.arm_cmd.allFinite()) {  // no arm motion while landing
    s.arm_frozen = true;
    s.frozen_cmd = in.arm_cmd;
  }
  std::uint32_t now = 0;
  const bool imu_finite = in.gyro_B.allFinite() && in.accel_B.allFinite();
  if (!imu_finite) now |= kHealthImuLost;
  // IMU repeating itself: all six values bit-identical to last period's
  if (monitored(in.imu_period) && imu_finite) {
    if (s.have_imu && in.gyro_B == s.last_gyro && in.accel_B == s.last_accel) s.imu_same_time += dt;
    else s.imu_same_time = 0;
    s.last_gyro = in.gyro_B;
    s.last_accel = in.accel_B;
    s.have_imu = true;
  } else {
    s.imu_same_time = 0;
    s.have_imu = false;
  }
  // the small margin keeps a float sum of dt from missing the threshold by a rounding
  if (monitored(in.imu_period) && s.imu_same_time >= real(p.imu_stuck_samples) * in.imu_period * real(0.999))
    now |= kHealthImuStuck;
  if (link_lost(p, in.mocap_period, in.mocap_fixes, dt, s.mocap_seen, s.mocap_stale_time)) now |= kHealthMocapLost;
  if (link_lost(p, in.radio_period, in.radio_packets, dt, s.radio_seen, s.radio_stale_time)) now |= kHealthRadioLost;
  // hold while any of them lasts; a long hold lands
  const bool hold_now = (now & (kHealthImuStuck | kHealthMocapLost | kHealthRadioLost)) != 0;
  if (hold_now && !s.holding) {
    s.holding = true;
    s.hold_time = 0;
    if (!s.rejoining) {  // a new hold: where the vehicle was told to be; during a rejoin: where it got to
      s.hold_W = in.sp_pos_W.allFinite() ? in.sp_pos_W : s.last_pos_W;
      s.hold_cmd = s.arm_frozen ? s.frozen_cmd : (in.arm_cmd.allFinite() ? in.arm_cmd : Vec3::Zero());
    }
    s.hold_yaw = std::isfinite(in.sp_yaw) ? in.sp_yaw : real(0);
    s.rejoining = false;
  } else if (hold_now) {
    s.hold_time += dt;
  } else if (s.holding) {
    s.holding = false;
    s.rejoining = true;
  }
  if (s.rejoining) {  // back to the live setpoint at bounded speed
    bool back = true;
    if (in.sp_pos_W.allFinite()) {
      const Vec3 d = in.sp_pos_W - s.hold_W;
      const real step = p.rejoin_speed * dt, n = d.norm();
      if (n > step) {
        s.hold_W += d * (step / n);
        back = false;
      } else {
        s.hold_W = in.sp_pos_W;
      }
    }
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(in.arm_sp[i])) continue;
      const real d = in.arm_sp[i] - s.hold_cmd[i], step = p.rejoin_rate * dt;
      if (std::fabs(d) > step) {
        s.hold_cmd[i] += d > 0 ? step : -step;
        back = false;
      } else {
        s.hold_cmd[i] = in.arm_sp[i];
      }
    }
    s.hold_yaw = std::isfinite(in.sp_yaw) ? in.sp_yaw : s.hold_yaw;
    if (back) s.rejoining = false;
  }
  if (s.holding && s.hold_time >= p.hold_land_time && !s.landing) {
    s.landing = true;
    s.land_W = in.pos_W.allFinite() ? in.pos_W : s.hold_W;
    if (!s.arm_frozen) {
      s.arm_frozen = true;
      s.frozen_cmd = s.hold_cmd;
    }
  }
  s.flags |= now;
  const bool held = s.holding || s.rejoining;
  if (held) now |= kHealthHold;
  if (held && !s.landing) {
    o.hold = true;
    o.hold_W = s.hold_W;
    o.hold_yaw = s.hold_yaw;
  }
  if (s.landing && s.arm_frozen && in.centre_arm && !s.arm_fault) {
    // a healthy Delta goes to equal joint angles (its platform centred below the base,
    // by the arms' symmetry) at the rejoin rate, so it does not touch down off to one side
    if (!s.centring) {  // the target: the mean of the joints when the landing froze them
      s.centring = true;
      s.centre_cmd = s.frozen_cmd.mean();
    }
    const real c = s.centre_cmd, step = p.rejoin_rate * dt;
    for (int i = 0; i < 3; ++i) s.frozen_cmd[i] += std::max(-step, std::min(step, c - s.frozen_cmd[i]));
  }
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
  } else if (held) {  // frozen for the hold only (rate-limited back on the rejoin)
    now |= kHealthArmFrozen;
    o.arm_frozen = true;
    o.frozen_cmd = s.hold_cmd;
  }
  o.flags = s.flags | now;
  return o;
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
