// Motion capture: position and attitude of the airframe sampled at rate_hz,
// with Gaussian noise (position per axis, attitude as a rotation vector applied
// in B), delivered latency seconds later (a fixed-size queue, no allocation).
#pragma once

#include <Eigen/Geometry>

#include "dqp/rng.hpp"
#include "dqp/rotation_vector.hpp"

namespace dqp {

struct MocapParams {
  double rate_hz = 100.0;
  double latency = 0.01;          // [s]
  double position_noise = 5e-4;   // 1-sigma per axis [m]
  double attitude_noise = 3.5e-3; // 1-sigma per axis [rad]
};

struct MocapSample {
  double t_meas = 0;   // time the pose was true [s]
  long deliver_tick = 0;
  Eigen::Vector3d pos_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
};

constexpr int kMocapQueue = 64;

struct MocapState {
  MocapSample queue[kMocapQueue];
  int head = 0, size = 0;
  Rng rng;
  MocapSample last;  // last delivered
  long delivered = 0;
};

inline void mocap_reset(MocapState& s, std::uint64_t seed) {
  s = MocapState{};
  s.rng.seed(seed, kStreamMocap);
}

// Measure now (tick, time t); returns false if the queue is full (latency too long).
inline bool mocap_measure(const MocapParams& p, MocapState& s, long tick, long latency_ticks, double t,
                          const Eigen::Vector3d& pos_W, const Eigen::Quaterniond& q_WB, bool perfect) {
  if (s.size == kMocapQueue) return false;
  MocapSample m;
  m.t_meas = t;
  m.deliver_tick = tick + latency_ticks;
  if (perfect) {
    m.pos_W = pos_W;
    m.q_WB = q_WB;
  } else {
    Eigen::Vector3d n, r;  // drawn in this order: x, y, z of n, then of r
    for (int k = 0; k < 3; ++k) n[k] = s.rng.normal();
    m.pos_W = pos_W + p.position_noise * n;
    for (int k = 0; k < 3; ++k) r[k] = s.rng.normal();
    m.q_WB = (q_WB * quat_from_rotation_vector(p.attitude_noise * r)).normalized();
  }
  s.queue[(s.head + s.size) % kMocapQueue] = m;
  ++s.size;
  return true;
}

// Pop the oldest sample due at `tick`, if any.
inline bool mocap_deliver(MocapState& s, long tick, MocapSample& out) {
  if (s.size == 0 || s.queue[s.head].deliver_tick > tick) return false;
  out = s.queue[s.head];
  s.head = (s.head + 1) % kMocapQueue;
  --s.size;
  s.last = out;
  ++s.delivered;
  return true;
}

}  // namespace dqp
