// Radio: the ground station sends a setpoint packet every 1/rate_hz; each is
// lost with probability loss (independent, seeded) or arrives after
// latency + U(0, jitter). The vehicle applies the newest packet that arrived,
// keeps the last setpoint in between, drops a packet older than one already
// applied (counted late), and counts lost packets from gaps in the sequence.
#pragma once

#include <limits>

#include "dqp/rng.hpp"

namespace dqp {

struct RadioParams {
  double rate_hz = 100.0;
  double latency = 0.004;  // [s]
  double jitter = 0.002;   // [s], uniform on [0, jitter]
  double loss = 0.02;      // packet-loss probability [-]
};

struct Setpoint {
  double pos_W[3] = {0, 0, 0};
  double vel_W[3] = {0, 0, 0};
  double yaw = 0;
  double arm[3] = {0, 0, 0};  // arm target (Delta platform in D, or joint angles)
  double acc_W[3] = {0, 0, 0};  // reference acceleration [m/s^2] (position-loop feedforward)
  // arm target SimConfig::preview_horizon ahead (NaN: no preview)
  double arm_ahead[3] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::quiet_NaN()};
  double torque_ff_B[3] = {0, 0, 0};  // feedforward torque sent from the ground (an oracle) [N m, B]
  double force_ff_B[3] = {0, 0, 0};   // feedforward force [N, B]
};

struct Packet {
  long seq = 0;
  long deliver_tick = 0;
  Setpoint sp;
};

constexpr int kRadioQueue = 128;

struct RadioState {
  Packet queue[kRadioQueue];  // unordered slots; size small
  int size = 0;
  Rng rng;
  long sent = 0, dropped_in_air = 0;  // ground-side truth
  long received = 0, late = 0, last_seq = -1;  // vehicle side
  long lost_seen = 0;  // vehicle's count: sequence gaps
  Setpoint current;
};

inline void radio_reset(RadioState& s, std::uint64_t seed, const Setpoint& initial) {
  s = RadioState{};
  s.rng.seed(seed, kStreamRadio);
  s.current = initial;
}

// Ground sends one packet at `tick`; physics period dt [s].
inline void radio_send(const RadioParams& p, RadioState& s, long tick, double dt, const Setpoint& sp) {
  const long seq = s.sent++;
  const bool lost = s.rng.uniform() <= p.loss;  // uniform on (0, 1]: P(lost) = loss
  const double delay = p.latency + p.jitter * s.rng.uniform();
  if (lost || s.size == kRadioQueue) {
    ++s.dropped_in_air;
    return;
  }
  Packet& k = s.queue[s.size++];
  k.seq = seq;
  k.deliver_tick = tick + long(delay / dt + 0.5);
  k.sp = sp;
}

// Vehicle side at `tick`: apply arrivals; returns true if the setpoint changed.
inline bool radio_receive(RadioState& s, long tick) {
  bool changed = false;
  for (int i = 0; i < s.size;) {
    if (s.queue[i].deliver_tick <= tick) {
      const Packet k = s.queue[i];
      s.queue[i] = s.queue[--s.size];
      if (k.seq > s.last_seq) {
        s.lost_seen += k.seq - s.last_seq - 1;
        s.last_seq = k.seq;
        s.current = k.sp;
        ++s.received;
        changed = true;
      } else {
        ++s.late;  // already counted as lost when a newer one came; it did arrive
        --s.lost_seen;
        ++s.received;
      }
    } else {
      ++i;
    }
  }
  return changed;
}

}  // namespace dqp
