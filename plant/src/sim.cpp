// The stepping loop (see dqp/sim.hpp for the order of the work in a tick).
#include "dqp/sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <stdexcept>

#include "dq/mixer.hpp"
#include "dq/rotation.hpp"

namespace dqp {

namespace {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Mat3 = Eigen::Matrix3d;
// MuJoCo's arrays: 3-vectors, quaternions (w, x, y, z), row-major 3x3 matrices
// (xmat: v_world = xmat v_local).
using Mat3RowMajor = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
Vec3 v3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }
Quat q4(const mjtNum* p) { return Quat(p[0], p[1], p[2], p[3]); }
Mat3 m33(const mjtNum* p) { return Eigen::Map<const Mat3RowMajor>(p); }
void store(const Vec3& v, double* p) {
  p[0] = v[0];
  p[1] = v[1];
  p[2] = v[2];
}
void store(const Quat& q, double* p) {
  p[0] = q.w();
  p[1] = q.x();
  p[2] = q.y();
  p[3] = q.z();
}

std::vector<std::string> cols(const char* const* names, int n) {
  std::vector<std::string> out;
  out.reserve(std::size_t(n) + 1);
  out.emplace_back("t");
  for (int i = 0; i < n; ++i) out.emplace_back(names[i]);
  return out;
}

}  // namespace

std::vector<std::string> stream_columns(int stream) {
  switch (stream) {
    case kTruth: return cols(kTruthColumns, std::size(kTruthColumns));
    case kMotors: return cols(kMotorsColumns, std::size(kMotorsColumns));
    case kBattery: return cols(kBatteryColumns, std::size(kBatteryColumns));
    case kAir: return cols(kAirColumns, std::size(kAirColumns));
    case kImu: return cols(kImuColumns, std::size(kImuColumns));
    case kMocap: return cols(kMocapColumns, std::size(kMocapColumns));
    case kEstimate: return cols(kEstimateColumns, std::size(kEstimateColumns));
    case kControl: return cols(kControlColumns, std::size(kControlColumns));
    case kRadio: return cols(kRadioColumns, std::size(kRadioColumns));
    case kServo: return cols(kServoColumns, std::size(kServoColumns));
    case kTelemetry: return cols(kTelemetryColumns, kTelemetrySize);
    case kArm: return cols(kArmColumns, std::size(kArmColumns));
    default: throw std::out_of_range("stream id");
  }
}

Sim::Sim(mjModel* m, mjData* d, const SimConfig& cfg, const PropulsionParams& prop,
         const BatteryParams& bat, const AtmosphereParams& atm, const WindParams& wind, const ImuParams& imu,
         const MocapParams& mocap, const EstimatorParams& est, const RadioParams& radio,
         const ServoParams& servo, std::vector<Waypoint> trajectory, std::vector<PlantEvent> events)
    : m_(m), d_(d), cfg_(cfg), prop_(prop), bat_(bat), atm_(atm), wind_(wind), imu_(imu), mocap_(mocap),
      est_(est), radio_(radio), servo_(servo), traj_(std::move(trajectory)), events_(std::move(events)),
      dt_(m->opt.timestep) {
  if (cfg_.airframe_body < 1 || cfg_.airframe_body >= m->nbody) throw std::invalid_argument("airframe body id");
  if (m->jnt_type[m->body_jntadr[cfg_.airframe_body]] != mjJNT_FREE)
    throw std::invalid_argument("the airframe body's first joint must be a free joint");
  if (m->opt.integrator == mjINT_RK4)
    throw std::invalid_argument("integrator RK4 cannot be split into mj_step1/mj_step2; use Euler or implicitfast");
  if (traj_.empty()) throw std::invalid_argument("the setpoint trajectory needs at least one waypoint");
  for (std::size_t i = 1; i < traj_.size(); ++i)
    if (!(traj_[i].t >= traj_[i - 1].t)) throw std::invalid_argument("the setpoint trajectory's times must not decrease");
  std::sort(events_.begin(), events_.end(), [](const PlantEvent& a, const PlantEvent& b) { return a.tick < b.tick; });
  for (int i = 0; i < kNumStreams; ++i) logs_[i].columns = stream_columns(i);
  for (int i = 0; i < kNumStreams; ++i) logs_[i].name = kStreamNames[i];
  for (int i = 0; i < 4; ++i) logs_[i].every = std::max(1L, cfg_.log_every[i]);
  logs_[kImu].every = cfg_.imu_every;
  logs_[kMocap].every = cfg_.mocap_every;
  logs_[kEstimate].every = cfg_.ctrl_every;
  logs_[kControl].every = cfg_.ctrl_every;
  logs_[kRadio].every = cfg_.radio_every;
  logs_[kServo].every = std::max(1L, cfg_.log_every[0]);
  logs_[kTelemetry].every = cfg_.ctrl_every;
  logs_[kArm].every = std::max(1L, cfg_.log_every[0]);
  if ((cfg_.arm_force_adr >= 0) != (cfg_.arm_torque_adr >= 0) || (cfg_.arm_force_adr >= 0 && cfg_.arm_site < 0) ||
      (cfg_.arm_force_adr >= 0 && (cfg_.arm_force_adr + 3 > m->nsensordata || cfg_.arm_torque_adr + 3 > m->nsensordata)) ||
      cfg_.arm_site >= m->nsite || cfg_.ee_site >= m->nsite)
    throw std::invalid_argument("arm sensor / site ids");
  if (cfg_.gripper_actuator >= m->nu) throw std::invalid_argument("gripper actuator id");
  // the contact gate: off when MuJoCo's contacts are off already or the model has flexes;
  // its tables come from the model's geoms (configure_gate), here and again at every run()
  gate_on_ = cfg_.contact_gate && !(m->opt.disableflags & (mjDSBL_CONTACT | mjDSBL_CONSTRAINT)) && m->nflex == 0;
  configure_gate();
}

void Sim::configure_gate() {
  // every geom that can collide; none (the gate off) when the contact parameters are overridden
  // (mjENBL_OVERRIDE: o_margin for every pair), or when a geom has no bounding sphere the test
  // can use (height fields, SDFs), is a plane on a moving body (the test takes planes as fixed
  // half-spaces) or rides on a mocap body (moved by mocap_pos between ticks: its cvel is 0, so
  // the test's travel bound would not hold). What the test needs of a geom and of a pair that does not change from tick
  // to tick is worked out here, once per run() (a caller may edit the model between runs:
  // margins, contype, pairs), not in every tick's test.
  const mjModel* m = m_;
  gate_.clear();
  gate_pairs_.clear();
  if (!gate_on_ || (m->opt.enableflags & mjENBL_OVERRIDE)) return;
  const std::size_t ng = std::size_t(m->ngeom);
  gate_index_.assign(ng, -1);  // geom -> its place in gate_
  gate_in_pair_.assign(ng, 0);
  gate_pair_margin_.assign(ng, 0.0);  // the largest margin of a geom's explicit pairs
  for (int p = 0; p < m->npair; ++p)
    for (const int g : {m->pair_geom1[p], m->pair_geom2[p]}) {
      gate_in_pair_[g] = 1;
      gate_pair_margin_[g] = std::max(gate_pair_margin_[g], double(m->pair_margin[p]));
    }
  for (int g = 0; g < m->ngeom; ++g) {
    if (!(m->geom_contype[g] || m->geom_conaffinity[g] || gate_in_pair_[g])) continue;
    const int type = m->geom_type[g], b = m->geom_bodyid[g];
    if (type == mjGEOM_HFIELD || type == mjGEOM_SDF || (type != mjGEOM_PLANE && !(m->geom_rbound[g] > 0)) ||
        (type == mjGEOM_PLANE && m->body_weldid[b] != 0) || m->body_mocapid[m->body_weldid[b]] >= 0) {
      gate_.clear();
      return;
    }
    gate_index_[g] = int(gate_.size());
    GateGeom e;
    e.geom = g;
    e.body = b;
    e.root = m->body_rootid[b];
    e.plane = type == mjGEOM_PLANE;
    // bounding radius (planes: 0, their normal below) + margin: a dynamic pair's margin is the
    // larger geom margin, an explicit pair's its pair_margin, so each geom's sphere grows by
    // the larger of the two it can take part in. The sum is the tick's first one (radius +
    // margin, then + travel): the same bits as summed in the tick.
    e.radius = (e.plane ? 0.0 : m->geom_rbound[g]) + std::max(double(m->geom_margin[g]), gate_pair_margin_[g]);
    gate_.push_back(e);
  }
  const int n = int(gate_.size());
  gate_explicit_.assign(std::size_t(n) * std::size_t(n), 0);  // n x n over gate_: 1 for an explicit <pair>
  for (int p = 0; p < m->npair; ++p) {
    const int i = gate_index_[m->pair_geom1[p]], j = gate_index_[m->pair_geom2[p]];
    gate_explicit_[std::size_t(i) * n + j] = gate_explicit_[std::size_t(j) * n + i] = 1;
  }
  // the pairs the test looks at, in the order (i < j) it took them: MuJoCo's own filters
  // for the dynamic pairs (one body's geoms never collide, nor two static ones; an explicit
  // pair always does), two planes never
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const GateGeom &a = gate_[i], &b = gate_[j];
      if (!gate_explicit_[std::size_t(i) * n + j]) {
        if (a.body == b.body) continue;
        if (m->body_weldid[a.body] == 0 && m->body_weldid[b.body] == 0) continue;
      }
      if (a.plane && b.plane) continue;
      gate_pairs_.push_back({i, j, a.plane ? i : b.plane ? j : -1});
    }
  gate_c_.resize(3 * std::size_t(n));
  gate_r_.resize(std::size_t(n));
}

bool Sim::contacts_possible() {
  configure_gate();  // the model as it is now (a caller may have edited it)
  return gate_test();
}

bool Sim::gate_test() const {
  const mjModel* m = m_;
  const mjData* d = d_;
  const int n = int(gate_.size());
  if (n == 0 || (m->opt.enableflags & mjENBL_OVERRIDE)) return true;  // the gate is off
  // per geom: centre, bounding radius + margin + travel (planes: radius 0, their normal below)
  double* c = gate_c_.data();
  double* r = gate_r_.data();
  for (int i = 0; i < n; ++i) {
    const GateGeom& e = gate_[i];
    const mjtNum* p = d->geom_xpos + 3 * e.geom;
    // the speed of the geom's centre: body velocity at the tree's centre of mass (cvel: angular,
    // linear) moved to the centre, bounded by |v| + |w| |p - com|
    const mjtNum* v = d->cvel + 6 * e.body;
    const mjtNum* com = d->subtree_com + 3 * e.root;
    const double w = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double lin = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
    const double arm = std::sqrt((p[0] - com[0]) * (p[0] - com[0]) + (p[1] - com[1]) * (p[1] - com[1]) +
                                 (p[2] - com[2]) * (p[2] - com[2]));
    const double travel = 2.0 * dt_ * (lin + w * arm) + 0.01;
    for (int k = 0; k < 3; ++k) c[3 * i + k] = p[k];
    r[i] = e.radius + travel;
  }
  for (const GatePair& q : gate_pairs_) {
    const int i = q.i, j = q.j;
    if (q.plane >= 0) {
      // the sphere's height above the plane (the plane's z axis; unbounded in x, y)
      const int gp = gate_[q.plane].geom;
      const double* o = q.plane == i ? c + 3 * j : c + 3 * i;
      const mjtNum* mat = d->geom_xmat + 9 * gp;
      const mjtNum* pp = d->geom_xpos + 3 * gp;
      const double h = mat[2] * (o[0] - pp[0]) + mat[5] * (o[1] - pp[1]) + mat[8] * (o[2] - pp[2]);
      if (h <= r[i] + r[j]) return true;
      continue;
    }
    const double dx = c[3 * i] - c[3 * j], dy = c[3 * i + 1] - c[3 * j + 1], dz = c[3 * i + 2] - c[3 * j + 2];
    const double rr = r[i] + r[j];
    if (dx * dx + dy * dy + dz * dz <= rr * rr) return true;
  }
  return false;
}

Setpoint Sim::interpolate(double t) const {
  if (t <= traj_.front().t || traj_.size() == 1) return traj_.front().sp;
  if (t >= traj_.back().t) {
    Setpoint s = traj_.back().sp;
    for (double& v : s.vel_W) v = 0;
    for (double& v : s.acc_W) v = 0;
    return s;
  }
  // the first waypoint at or after t (k >= 1; the times never decrease), walked to from the hint
  std::size_t k = std::min(std::max<std::size_t>(seg_hint_, 1), traj_.size() - 1);
  while (k > 1 && traj_[k - 1].t >= t) --k;
  while (traj_[k].t < t) ++k;
  seg_hint_ = k;
  const Waypoint& a = traj_[k - 1];
  const Waypoint& b = traj_[k];
  const double T = b.t - a.t, f = (t - a.t) / T;
  Setpoint s;
  for (int i = 0; i < 3; ++i) {
    s.pos_W[i] = a.sp.pos_W[i] + f * (b.sp.pos_W[i] - a.sp.pos_W[i]);
    s.vel_W[i] = a.sp.vel_W[i] + f * (b.sp.vel_W[i] - a.sp.vel_W[i]);  // the waypoints' velocity, linear
    s.arm[i] = a.sp.arm[i] + f * (b.sp.arm[i] - a.sp.arm[i]);
    s.acc_W[i] = a.sp.acc_W[i] + f * (b.sp.acc_W[i] - a.sp.acc_W[i]);  // the waypoints' acceleration, linear
    s.torque_ff_B[i] = a.sp.torque_ff_B[i] + f * (b.sp.torque_ff_B[i] - a.sp.torque_ff_B[i]);
    s.force_ff_B[i] = a.sp.force_ff_B[i] + f * (b.sp.force_ff_B[i] - a.sp.force_ff_B[i]);
  }
  s.yaw = a.sp.yaw + f * (b.sp.yaw - a.sp.yaw);
  return s;
}

Setpoint Sim::reference(double t) const {
  Setpoint s = interpolate(t);
  // the waypoints' own arm_ahead is never used: the preview is the arm target ahead
  for (int i = 0; i < 3; ++i) s.arm_ahead[i] = NAN;
  if (cfg_.preview_horizon > 0) {
    const Setpoint a = interpolate(t + cfg_.preview_horizon);
    for (int i = 0; i < 3; ++i) s.arm_ahead[i] = a.arm[i];
  }
  return s;
}

void Sim::reserve_logs(long n) {
  for (int i = 0; i < kNumStreams; ++i) logs_[i].reserve(n / std::max(1L, logs_[i].every) + 2 + kMocapQueue);
}

void Sim::reset(double rotor_omega) {
  tick_ = 0;
  term_ = Termination::running;
  next_event_ = 0;
  met_ = Metrics{};
  low_s_ = sat_s_ = 0;
  for (int i = 0; i < 3; ++i) stall_was_[i] = false;
  imu_stuck_was_ = false;
  battery_reset(bat_, bat_s_);
  // a hover speed beyond what the pack can drive (an overloaded vehicle) starts at full speed instead
  rotor_omega = std::min(rotor_omega, rotor_speed_target(prop_, 1.0, bat_s_.voltage));
  for (double& w : rotor_s_.omega) w = rotor_omega;
  wind_reset(wind_, wind_s_, dt_, cfg_.seed);
  imu_reset(imu_, imu_s_, cfg_.seed);
  mocap_reset(mocap_s_, cfg_.seed);
  radio_reset(radio_s_, cfg_.seed, reference(0.0));
  d_->time = 0;
  mj_forward(m_, d_);
  const int b = cfg_.airframe_body;
  const int dof = m_->jnt_dofadr[m_->body_jntadr[b]];
  estimator_reset(est_s_, 0.0, v3(d_->xpos + 3 * b), v3(d_->qvel + dof), q4(d_->xquat + 4 * b));
  have_v_prev_ = false;
  for (int i = 0; i < 3; ++i) {
    bus_goal_[i] = cfg_.n_servos ? d_->qpos[cfg_.servo_qpos[i]] : 0.0;
    cout_.servo_goal[i] = bus_goal_[i];
    fb_now_[i] = fb_pending_[i] = cfg_.n_servos ? servo_quantize(servo_, bus_goal_[i]) : 0.0;
    load_now_[i] = load_pending_[i] = cfg_.n_servos ? 0.0 : NAN;
    servo_tau_[i] = 0;
  }
  load_rng_.seed(cfg_.seed, kStreamServoLoad);
  fb_deliver_ = -1;
  const double hover_u = dq::esc_command(rotor_omega, prop_.omega_max, bat_s_.voltage, prop_.v_nominal);
  for (double& u : cout_.motor_cmd) u = hover_u;
  for (int i = 0; i < mjNWARNING; ++i) warn_base_[i] = d_->warning[i].number;
  if (ctrl_) ctrl_->reset();
}

Termination Sim::run(long n) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  configure_gate();  // the contact gate's tables from the model as it is now
  for (long k = 0; k < n && term_ == Termination::running; ++k) step_once();
  if (cfg_.profile) met_.seconds_total += std::chrono::duration<double>(clock::now() - t0).count();
  return term_;
}

void Sim::step_once() {
  mjModel* m = m_;
  mjData* d = d_;
  const long k = tick_;
  const double t = k * dt_;
  using clock = std::chrono::steady_clock;
  clock::time_point c0;
  if (cfg_.profile) c0 = clock::now();
  // no geom near another: the collision pass would find nothing (gate_test), skip it;
  // the model's own flags come back as they were, also when mj_step1 throws
  if (!gate_.empty() && !gate_test()) {
    struct Restore {
      int& flags;
      const int saved;
      ~Restore() { flags = saved; }
    } restore{m->opt.disableflags, m->opt.disableflags};
    m->opt.disableflags |= mjDSBL_CONTACT;
    ++met_.gated_ticks;
    mj_step1(m, d);
  } else {
    mj_step1(m, d);
  }
  if (cfg_.profile) met_.seconds_mujoco += std::chrono::duration<double>(clock::now() - c0).count();

  // ---- truth ----
  const int b = cfg_.airframe_body;
  const int dof = m->jnt_dofadr[m->body_jntadr[b]];
  const Vec3 pos_W = v3(d->xpos + 3 * b);
  const Vec3 vel_W = v3(d->qvel + dof);
  const Vec3 omega_B = v3(d->qvel + dof + 3);
  const Quat q_WB = q4(d->xquat + 4 * b);
  const Mat3 R = m33(d->xmat + 9 * b);
  double arm[3] = {NAN, NAN, NAN};
  for (int i = 0; i < cfg_.n_servos; ++i) arm[i] = d->qpos[cfg_.servo_qpos[i]];

  // IMU site: specific force from the finite difference of its velocity (one tick behind).
  const Mat3 Rs = cfg_.imu_site >= 0 ? m33(d->site_xmat + 9 * cfg_.imu_site) : R;
  mjtNum vel6[6];
  if (cfg_.imu_site >= 0) mj_objectVelocity(m, d, mjOBJ_SITE, cfg_.imu_site, vel6, 0);
  else mj_objectVelocity(m, d, mjOBJ_BODY, b, vel6, 0);
  Vec3 acc_W = Vec3::Zero();
  if (have_v_prev_) acc_W = (1.0 / dt_) * (v3(vel6 + 3) - v3(v_site_prev_));
  std::memcpy(v_site_prev_, vel6 + 3, sizeof(v_site_prev_));
  have_v_prev_ = true;
  const Vec3 g_W = v3(m->opt.gravity);
  const Vec3 f_imu = Rs.transpose() * (acc_W - g_W);
  const Vec3 w_imu = Rs.transpose() * (R * omega_B);

  // ---- air ----
  const FaultEffects fx = faults_.empty() ? FaultEffects{} : faults_at(faults_, k);
  const Vec3 wind_W = wind_step(wind_, wind_s_) + fx.gust_W;
  rho_ = isa_density(atm_, pos_W.z());

  // ---- radio: ground sends, vehicle receives ----
  const Setpoint ref = reference(t);
  bool sent = false, lost = false;
  if (k % cfg_.radio_every == 0) {
    const long before = radio_s_.dropped_in_air;
    if (fx.radio_blackout) {
      RadioParams lost_all = radio_;
      lost_all.loss = 1.0;
      radio_send(lost_all, radio_s_, k, dt_, ref);
    } else {
      radio_send(radio_, radio_s_, k, dt_, ref);
    }
    sent = true;
    lost = radio_s_.dropped_in_air != before;
  }
  radio_receive(radio_s_, k);

  // ---- mocap and IMU into the estimator ----
  if (k % cfg_.mocap_every == 0 && !fx.mocap_loss)
    mocap_measure(mocap_, mocap_s_, k, cfg_.mocap_latency_ticks, t, pos_W, q_WB, cfg_.perfect_sensors);
  MocapSample fix;
  while (mocap_deliver(mocap_s_, k, fix)) {
    if (!cfg_.perfect_sensors) estimator_correct(est_, est_s_, fix, cfg_.mocap_every * dt_);
    if (double* r = logs_[kMocap].push()) {
      r[0] = t; r[1] = fix.t_meas;
      store(fix.pos_W, r + 2);
      store(fix.q_WB, r + 5);
    }
  }
  if (fx.imu_stuck && !imu_stuck_was_) {
    imu_stuck_gyro_ = imu_s_.gyro;
    imu_stuck_accel_ = imu_s_.accel;
  }
  imu_stuck_was_ = fx.imu_stuck;
  if (k % cfg_.imu_every == 0 && !fx.imu_dropout) {
    if (cfg_.perfect_sensors) {
      imu_s_.gyro = w_imu;
      imu_s_.accel = f_imu;
    } else {
      imu_sample(imu_, imu_s_, w_imu, f_imu);
    }
    if (fx.imu_stuck) {
      imu_s_.gyro = imu_stuck_gyro_;
      imu_s_.accel = imu_stuck_accel_;
    }
    if (!cfg_.perfect_sensors)
      estimator_predict(est_s_, t, imu_s_.gyro, imu_s_.accel, g_W, cfg_.imu_every * dt_);
    if (double* r = logs_[kImu].push()) {
      r[0] = t;
      store(imu_s_.gyro, r + 1);
      store(imu_s_.accel, r + 4);
    }
  }

  // ---- servo present positions: read at the bus ticks, arrive feedback_latency_ticks later ----
  if (cfg_.n_servos) {
    if (fb_deliver_ >= 0 && k >= fb_deliver_) {
      for (int i = 0; i < 3; ++i) fb_now_[i] = fb_pending_[i], load_now_[i] = load_pending_[i];
      fb_deliver_ = -1;
    }
    if (k % cfg_.bus_every == 0) {
      // the load: the torque each servo delivers (last tick's), as its present-load register reports it
      for (int i = 0; i < cfg_.n_servos; ++i) {
        fb_pending_[i] = cfg_.ideal_servo_omega > 0 ? arm[i] : servo_quantize(servo_, arm[i]);
        const double noise = cfg_.perfect_sensors ? 0.0 : servo_.load_noise * load_rng_.normal();
        load_pending_[i] = cfg_.ideal_servo_omega > 0 ? servo_tau_[i] : servo_load_reading(servo_, servo_tau_[i], noise);
      }
      fb_deliver_ = k + std::max(0L, cfg_.feedback_latency_ticks);
      if (cfg_.feedback_latency_ticks <= 0)
        for (int i = 0; i < 3; ++i) fb_now_[i] = fb_pending_[i], load_now_[i] = load_pending_[i];
    }
  }

  // ---- controller ----
  if (k % cfg_.ctrl_every == 0) {
    ControllerInput& c = cin_;
    c.t = t;
    c.dt = cfg_.ctrl_every * dt_;
    if (cfg_.perfect_sensors) {
      store(pos_W, c.pos_W); store(vel_W, c.vel_W); store(q_WB, c.quat_WB); store(omega_B, c.omega_B);
    } else {
      store(est_s_.pos_W, c.pos_W); store(est_s_.vel_W, c.vel_W); store(est_s_.q_WB, c.quat_WB);
      store(est_s_.omega_B, c.omega_B);
    }
    const Setpoint& sp = radio_s_.current;
    for (int i = 0; i < 3; ++i) {
      c.sp_pos_W[i] = sp.pos_W[i];
      c.sp_vel_W[i] = sp.vel_W[i];
      c.sp_acc_W[i] = sp.acc_W[i];
      c.sp_arm[i] = sp.arm[i];
      c.arm_angle[i] = fb_now_[i];
      c.arm_load[i] = cfg_.n_servos && servo_.read_load ? load_now_[i] : NAN;
      c.sp_arm_ahead[i] = sp.arm_ahead[i];
      c.sp_torque_ff_B[i] = sp.torque_ff_B[i];
      c.sp_force_ff_B[i] = sp.force_ff_B[i];
    }
    c.sp_yaw = sp.yaw;
    c.battery_V = bat_s_.voltage;
    c.imu_period = cfg_.imu_every * dt_;
    c.mocap_period = cfg_.mocap_every * dt_;
    c.mocap_fixes = double(mocap_s_.delivered);
    c.radio_period = cfg_.radio_every * dt_;
    c.radio_packets = double(radio_s_.received);
    store(imu_s_.gyro, c.gyro_B);
    store(imu_s_.accel, c.accel_B);
    if (fx.imu_dropout) {  // nothing from the IMU: the rates and accelerations are unknown
      for (int i = 0; i < 3; ++i) c.gyro_B[i] = c.accel_B[i] = c.omega_B[i] = NAN;
    }
    for (int i = 0; i < 3; ++i)
      if (fx.servo_silent[i]) c.arm_angle[i] = c.arm_load[i] = NAN;  // no reply on the bus
    if (cfg_.profile) c0 = clock::now();
    if (ctrl_) ctrl_->step(c, cout_);
    if (cfg_.profile) met_.seconds_controller += std::chrono::duration<double>(clock::now() - c0).count();
    if (double* r = logs_[kEstimate].push()) {
      r[0] = t;
      std::memcpy(r + 1, c.pos_W, 13 * sizeof(double));
    }
    if (double* r = logs_[kControl].push()) {
      r[0] = t;
      std::memcpy(r + 1, c.sp_pos_W, 3 * sizeof(double));
      r[4] = c.sp_yaw;
      std::memcpy(r + 5, cout_.motor_cmd, 7 * sizeof(double));
    }
    if (double* r = logs_[kTelemetry].push()) {
      r[0] = t;
      for (int i = 0; i < kTelemetrySize; ++i) r[1 + i] = NAN;
      if (ctrl_ && !ctrl_->telemetry(r + 1))
        for (int i = 0; i < kTelemetrySize; ++i) r[1 + i] = NAN;
    }
  }
  if (k % cfg_.bus_every == 0 || cfg_.ideal_servo_omega > 0)
    for (int i = 0; i < 3; ++i)
      if (!fx.servo_silent[i]) bus_goal_[i] = cout_.servo_goal[i];

  // ---- actuators and battery ----
  RotorOutput ro = propulsion_step(prop_, rotor_s_, cout_.motor_cmd, bat_s_.voltage, rho_, dt_);
  for (int i = 0; i < 4; ++i) {
    ro.thrust[i] *= fx.rotor_gain[i];
    ro.torque[i] *= fx.rotor_gain[i];
  }
  servo_current_ = 0;
  for (int i = 0; i < cfg_.n_servos; ++i) {
    const int dof_i = cfg_.servo_dof[i];
    if (fx.servo_stall[i] && !stall_was_[i]) stall_hold_[i] = arm[i];
    stall_was_[i] = fx.servo_stall[i];
    if (fx.servo_stall[i]) {  // stuck at its onset angle, with what torque is left
      ServoParams sp_i = servo_;
      sp_i.torque_limit = std::min(sp_i.torque_limit, std::max(0.0, fx.servo_stall_torque[i]));
      const ServoOutput so = servo_torque(sp_i, stall_hold_[i], arm[i], d->qvel[dof_i], bat_s_.voltage);
      servo_tau_[i] = so.torque;
      servo_current_ += so.current;
    } else if (cfg_.ideal_servo_omega > 0) {
      // stiff critically damped loop on the joint's inertia (diagonal of M, armature included)
      // diagonal of the sparse inertia (each CSR row ends on its diagonal)
      const double J = d->M[m->M_rowadr[dof_i] + m->M_rownnz[dof_i] - 1], w = cfg_.ideal_servo_omega;
      servo_tau_[i] = J * w * w * (bus_goal_[i] - arm[i]) - 2 * J * w * d->qvel[dof_i];
      servo_current_ += servo_.idle_current;
    } else {
      const ServoOutput so = servo_torque(servo_, bus_goal_[i], arm[i], d->qvel[dof_i], bat_s_.voltage);
      servo_tau_[i] = so.torque;
      servo_current_ += so.current;
    }
    d->qfrc_applied[dof_i] = servo_tau_[i];
  }
  if (fx.extra_resistance > 0) {
    BatteryParams sagged = bat_;
    sagged.resistance += fx.extra_resistance;
    battery_step(sagged, bat_s_, ro.current + servo_current_, dt_);
  } else {
    battery_step(bat_, bat_s_, ro.current + servo_current_, dt_);
  }

  // ---- wrench on the airframe: rotors (thrust + drag torque) and body drag ----
  Vec3 F_B = Vec3::Zero(), tau_B = Vec3::Zero();
  for (int i = 0; i < 4; ++i) {
    const Vec3 f(0, 0, ro.thrust[i]);
    F_B += f;
    tau_B += v3(cfg_.rotor_pos_B[i]).cross(f);
    tau_B.z() -= cfg_.rotor_spin[i] * ro.torque[i];
  }
  const bool dist_on = cfg_.dist_tick >= 0 && k >= cfg_.dist_tick && (cfg_.dist_end_tick < 0 || k < cfg_.dist_end_tick);
  if (dist_on) tau_B += v3(cfg_.dist_torque_B);
  F_B += body_drag(prop_, R.transpose() * (vel_W - wind_W), rho_);
  const Vec3 F_W = R * F_B;
  // xfrc_applied acts at the CoM (xipos): move the moment from the frame origin.
  const Vec3 tau_W = R * tau_B + (pos_W - v3(d->xipos + 3 * b)).cross(F_W);
  store(F_W, d->xfrc_applied + 6 * b);
  store(tau_W, d->xfrc_applied + 6 * b + 3);

  // ---- events: grasp / release the payload ----
  while (next_event_ < events_.size() && events_[next_event_].tick <= k) {
    const int e = cfg_.payload_eq;
    if (cfg_.gripper_actuator >= 0) {
      // the gripper: on at a grasp (it holds what it touches), off at a release
      d->ctrl[cfg_.gripper_actuator] = events_[next_event_].kind == 1 ? 1.0 : 0.0;
    } else if (e >= 0 && events_[next_event_].kind == 1) {
      // grasp where the payload is now: weld relpose = pose of body2 in body1's frame
      const int b1 = m->eq_obj1id[e], b2 = m->eq_obj2id[e];
      const Quat q1 = q4(d->xquat + 4 * b1), q2 = q4(d->xquat + 4 * b2);
      const Vec3 rel = q1.conjugate() * (v3(d->xpos + 3 * b2) - v3(d->xpos + 3 * b1));
      mjtNum* data = m->eq_data + mjNEQDATA * e;  // the model's copy (Python owns a private model)
      data[0] = data[1] = data[2] = 0;
      store(rel, data + 3);
      store(Quat(q1.conjugate() * q2), data + 6);
      d->eq_active[e] = 1;
    } else if (e >= 0) {
      d->eq_active[e] = 0;
    }
    ++next_event_;
  }

  // ---- logs ----
  if (k % logs_[kTruth].every == 0)
    if (double* r = logs_[kTruth].push()) {
      r[0] = t;
      store(pos_W, r + 1); store(vel_W, r + 4); store(q_WB, r + 7); store(omega_B, r + 11);
      for (int i = 0; i < 3; ++i) r[14 + i] = arm[i];
    }
  if (k % logs_[kMotors].every == 0)
    if (double* r = logs_[kMotors].push()) {
      r[0] = t;
      for (int i = 0; i < 4; ++i) {
        r[1 + i] = cout_.motor_cmd[i];
        r[5 + i] = rotor_s_.omega[i];
        r[9 + i] = ro.thrust[i];
      }
      r[13] = ro.current;
    }
  if (k % logs_[kBattery].every == 0)
    if (double* r = logs_[kBattery].push()) {
      r[0] = t; r[1] = bat_s_.voltage; r[2] = bat_s_.current; r[3] = bat_s_.soc;
      r[4] = bat_s_.energy_J; r[5] = bat_s_.charge_C; r[6] = bat_s_.loss_J;
    }
  if (k % logs_[kAir].every == 0)
    if (double* r = logs_[kAir].push()) {
      r[0] = t;
      store(wind_W, r + 1);
      r[4] = rho_;
    }
  if (sent)
    if (double* r = logs_[kRadio].push()) {
      r[0] = t; r[1] = double(radio_s_.sent - 1); r[2] = lost ? 1.0 : 0.0; r[3] = double(radio_s_.received);
      r[4] = double(radio_s_.lost_seen); r[5] = double(radio_s_.late);
      std::memcpy(r + 6, ref.pos_W, 3 * sizeof(double));
      r[9] = ref.yaw;
    }
  if (cfg_.n_servos && k % logs_[kServo].every == 0)
    if (double* r = logs_[kServo].push()) {
      r[0] = t;
      for (int i = 0; i < 3; ++i) {
        r[1 + i] = bus_goal_[i];
        r[4 + i] = arm[i];
        r[7 + i] = servo_tau_[i];
      }
      r[10] = servo_current_;
    }

  // ---- metrics and termination ----
  met_.max_position_error = std::max(met_.max_position_error, (pos_W - v3(ref.pos_W)).norm());
  const Quat q_ref(std::cos(0.5 * ref.yaw), 0, 0, std::sin(0.5 * ref.yaw));
  const double e_att2 = rotation_vector_from_quat(q_ref.conjugate() * q_WB).squaredNorm();
  met_.sum_sq_attitude_error += e_att2;
  met_.max_attitude_error = std::max(met_.max_attitude_error, std::sqrt(e_att2));
  met_.min_voltage = std::min(met_.min_voltage, bat_s_.voltage);
  ++met_.ticks;
  const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
  low_s_ = (pos_W.z() < ref.pos_W[2] - cfg_.overload_altitude_loss) ? low_s_ + dt_ : 0.0;
  bool saturated = true;
  for (double u : cout_.motor_cmd) saturated = saturated && u >= 0.99;
  sat_s_ = saturated ? sat_s_ + dt_ : 0.0;
  if (bat_s_.empty) term_ = Termination::battery_empty;
  else if (pos_W.z() < cfg_.crash_height || tilt > cfg_.max_tilt) term_ = Termination::crashed;
  else if (low_s_ >= cfg_.overload_time || sat_s_ >= cfg_.overload_time) term_ = Termination::overloaded;

  if (cfg_.profile) c0 = clock::now();
  mj_step2(m, d);
  if (cfg_.profile) met_.seconds_mujoco += std::chrono::duration<double>(clock::now() - c0).count();
  // ---- arm truth: sensors of mj_step2 (state at t) ----
  if (k % logs_[kArm].every == 0)
    if (double* r = logs_[kArm].push()) {
      r[0] = t;
      if (cfg_.arm_force_adr >= 0) {
        // the arm on the airframe: minus the sensed wrench; about the CoM (the
        // airframe frame's origin): tau = -T_s + (p_site - p_B) x (-F_s), in B
        const Mat3 Rsite = m33(d->site_xmat + 9 * cfg_.arm_site);
        const Vec3 Fa_W = -(Rsite * v3(d->sensordata + cfg_.arm_force_adr));
        const Vec3 Ta_W = -(Rsite * v3(d->sensordata + cfg_.arm_torque_adr));
        const Vec3 r_W = v3(d->site_xpos + 3 * cfg_.arm_site) - pos_W;
        store(Vec3(R.transpose() * (Ta_W + r_W.cross(Fa_W))), r + 1);
        store(Vec3(R.transpose() * Fa_W), r + 4);
      } else {
        for (int i = 1; i < 7; ++i) r[i] = 0;
      }
      if (cfg_.ee_site >= 0) store(v3(d->site_xpos + 3 * cfg_.ee_site), r + 7);
      else for (int i = 7; i < 10; ++i) r[i] = NAN;
      store(dq::euler_from_rotation(R), r + 10);  // roll, pitch, yaw (ZYX, eq. 3.1)
      for (int i = 0; i < 3; ++i) r[13 + i] = dist_on ? cfg_.dist_torque_B[i] : 0.0;
      // the payload body's pose (held or free), NaN without a payload body
      if (cfg_.payload_body >= 0) {
        const int bp = cfg_.payload_body;
        for (int i = 0; i < 3; ++i) r[16 + i] = d->xpos[3 * bp + i];
        for (int i = 0; i < 4; ++i) r[19 + i] = d->xquat[4 * bp + i];
      } else {
        for (int i = 16; i < 23; ++i) r[i] = NAN;
      }
    }
  ++tick_;
  long warnings = 0;
  for (int i = 0; i < mjNWARNING; ++i) warnings += d->warning[i].number - warn_base_[i];
  met_.mujoco_warnings = warnings;
  if (term_ == Termination::running) {
    if (warnings > 0) term_ = Termination::mujoco_warning;
    else if (!std::isfinite(d->qpos[0]) || !std::isfinite(d->qvel[0])) term_ = Termination::nonfinite;
  }
}

}  // namespace dqp
