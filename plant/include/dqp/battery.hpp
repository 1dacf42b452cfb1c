// Battery: n-series LiPo pack. Open-circuit voltage from state of charge (a
// per-cell table, linear interpolation), series internal resistance:
//   V = n OCV(soc) - I R,   d soc/dt = -I / (3600 C),   E = int V I dt.
// The pack is empty when soc <= 0 or V stays below n v_cutoff for hold_time.
#pragma once

#include <algorithm>

namespace dqp {

constexpr int kOcvPoints = 11;

struct BatteryParams {
  int cells = 3;                 // in series [-]
  double capacity_Ah = 0.841;    // rated capacity [A h]
  double resistance = 0.045;     // pack internal resistance [ohm]
  double soc_initial = 1.0;      // [-]
  double v_cutoff_cell = 3.3;    // loaded cut-off per cell [V]
  double hold_time = 0.2;        // time below cut-off that ends the flight [s]
  double avionics_current = 0.15;  // flight controller, radio, markers [A]
  // OCV per cell [V] at soc = 0, 0.1, ..., 1.
  double ocv[kOcvPoints] = {3.00, 3.45, 3.68, 3.74, 3.77, 3.79, 3.82, 3.87, 3.92, 4.03, 4.20};
};

struct BatteryState {
  double soc = 1.0;        // state of charge [-]
  double voltage = 0;      // terminal voltage [V]
  double current = 0;      // current drawn [A]
  double energy_J = 0;     // energy delivered at the terminals, int V I dt [J]
  double charge_C = 0;     // charge drawn, int I dt [C]
  double loss_J = 0;       // heat in the internal resistance, int I^2 R dt [J]
  double below_cutoff_s = 0;
  bool empty = false;
};

inline double battery_ocv_cell(const BatteryParams& p, double soc) {
  const double x = std::min(1.0, std::max(0.0, soc)) * (kOcvPoints - 1);
  const int i = std::min(kOcvPoints - 2, int(x));
  const double f = x - i;
  return p.ocv[i] + f * (p.ocv[i + 1] - p.ocv[i]);
}

inline double battery_ocv(const BatteryParams& p, double soc) { return p.cells * battery_ocv_cell(p, soc); }

inline void battery_reset(const BatteryParams& p, BatteryState& s) {
  s = BatteryState{};
  s.soc = p.soc_initial;
  s.voltage = battery_ocv(p, s.soc);
}

// One step dt [s] drawing current [A] (loads + avionics added here) over the step.
// The pack cannot deliver more than its short-circuit current OCV / R (the
// terminal voltage is then 0) nor more charge than it holds: the current is
// clamped to [0, OCV / R], and to what empties the pack within the step, so
// soc stays >= 0.
inline void battery_step(const BatteryParams& p, BatteryState& s, double load_current, double dt) {
  const double ocv = battery_ocv(p, s.soc);
  const double i_short = p.resistance > 0 ? ocv / p.resistance : load_current + p.avionics_current;
  const double i_left = std::max(0.0, s.soc) * 3600.0 * p.capacity_Ah / dt;
  const double i = std::min(std::min(i_short, i_left), std::max(0.0, load_current + p.avionics_current));
  s.current = i;
  s.voltage = std::max(0.0, ocv - i * p.resistance);  // sag = I R
  s.energy_J += s.voltage * i * dt;
  s.loss_J += i * i * p.resistance * dt;
  s.charge_C += i * dt;
  s.soc = std::max(0.0, s.soc - i * dt / (3600.0 * p.capacity_Ah));
  if (s.voltage < p.cells * p.v_cutoff_cell) s.below_cutoff_s += dt; else s.below_cutoff_s = 0;
  if (s.soc <= 0 || s.below_cutoff_s >= p.hold_time) s.empty = true;
}

}  // namespace dqp
