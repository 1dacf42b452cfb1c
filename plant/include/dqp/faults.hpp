// Fault injection into the simulated world: each fault acts from start_tick
// until end_tick (-1: to the end of the run) with a magnitude whose meaning
// depends on the kind. The plant applies them where the models are:
//   servo_stall      servo `index` (-1: all) stops following its goal: it
//                    holds the angle it had at the onset, its torque limited
//                    to `magnitude` x stall torque (0: limp)
//   servo_silent     servo `index` (-1: all) stops answering on the bus: goals
//                    are not applied (it holds its last goal) and the vehicle
//                    reads no angle (NaN) from it
//   imu_dropout      no IMU samples: the estimator is not propagated, the
//                    controller gets NaN gyro and acceleration
//   imu_stuck        the IMU repeats the sample it had at the onset
//   mocap_loss       no motion-capture fixes
//   radio_blackout   every setpoint packet is lost
//   battery_sag      extra internal resistance (a damaged cell) growing
//                    linearly from 0 at the start to `magnitude` [ohm] at the
//                    end, then held: the loaded voltage sags towards cut-off
//   motor_loss       rotor `index` gives (1 - magnitude) of its thrust and
//                    drag torque (a chipped propeller, a weak ESC)
//   wind_gust        `vec` [m/s] added to the wind, world frame
//   payload_release  handled as a payload event (the weld turns off)
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <vector>

namespace dqp {

enum class FaultKind : int {
  servo_stall = 1, servo_silent = 2, imu_dropout = 3, imu_stuck = 4, mocap_loss = 5, radio_blackout = 6,
  battery_sag = 7, motor_loss = 8, wind_gust = 9, payload_release = 10
};

struct Fault {
  FaultKind kind = FaultKind::motor_loss;
  long start_tick = 0;
  long end_tick = -1;  // -1: to the end
  double magnitude = 0;
  int index = -1;      // servo or rotor, -1: all
  Eigen::Vector3d vec = Eigen::Vector3d::Zero();
};

inline bool fault_active(const Fault& f, long tick) {
  if (f.kind == FaultKind::battery_sag) return tick >= f.start_tick;  // a damaged cell stays damaged
  return tick >= f.start_tick && (f.end_tick < 0 || tick < f.end_tick);
}

// What the active faults do this tick (filled by faults_at).
struct FaultEffects {
  bool servo_stall[3] = {false, false, false};
  Eigen::Vector3d servo_stall_torque = Eigen::Vector3d::Ones();  // fraction of the stall torque left
  bool servo_silent[3] = {false, false, false};
  bool imu_dropout = false, imu_stuck = false, mocap_loss = false, radio_blackout = false;
  double extra_resistance = 0;   // [ohm]
  Eigen::Vector4d rotor_gain = Eigen::Vector4d::Ones();
  Eigen::Vector3d gust_W = Eigen::Vector3d::Zero();  // [m/s]
  bool any = false;
};

inline FaultEffects faults_at(const std::vector<Fault>& faults, long tick) {
  FaultEffects e;
  for (const Fault& f : faults) {
    if (!fault_active(f, tick)) continue;
    e.any = true;
    switch (f.kind) {
      case FaultKind::servo_stall:
        for (int i = 0; i < 3; ++i)
          if (f.index < 0 || f.index == i) {
            e.servo_stall[i] = true;
            e.servo_stall_torque[i] = f.magnitude;
          }
        break;
      case FaultKind::servo_silent:
        for (int i = 0; i < 3; ++i)
          if (f.index < 0 || f.index == i) e.servo_silent[i] = true;
        break;
      case FaultKind::imu_dropout: e.imu_dropout = true; break;
      case FaultKind::imu_stuck: e.imu_stuck = true; break;
      case FaultKind::mocap_loss: e.mocap_loss = true; break;
      case FaultKind::radio_blackout: e.radio_blackout = true; break;
      case FaultKind::battery_sag: {
        const double span = double(f.end_tick - f.start_tick);
        const double ramp = (f.end_tick < 0 || span <= 0) ? 1.0 : std::min(1.0, double(tick - f.start_tick) / span);
        e.extra_resistance += f.magnitude * ramp;
        break;
      }
      case FaultKind::motor_loss:
        for (int i = 0; i < 4; ++i)
          if (f.index < 0 || f.index == i) e.rotor_gain[i] *= 1.0 - f.magnitude;
        break;
      case FaultKind::wind_gust:
        e.gust_W += f.vec;
        break;
      case FaultKind::payload_release: break;  // a payload event
    }
  }
  return e;
}

}  // namespace dqp
