// Batch runners of the environment models alone (no MuJoCo), for the physics
// tests: each drives one model with given inputs and returns its outputs.
#include <nanobind/stl/array.h>
#include <nanobind/stl/tuple.h>

#include <array>

#include <cmath>
#include <stdexcept>
#include <string>

#include "dqp/sim.hpp"
#include "plant_bindings.hpp"

namespace dqpb {

namespace {

void need(bool ok, const std::string& what) {
  if (!ok) throw nb::value_error(what.c_str());
}

}  // namespace

void bind_plant_models(nb::module_& m) {
  using namespace dqp;
  m.def(
      "propulsion_run",
      [](const PropulsionParams& p, In2 u, In1 voltage, double rho, double dt, double omega0) {
        const std::size_t n = u.shape(0);
        need(u.shape(1) == 4, "u must have shape (N, 4)");
        need(voltage.shape(0) == n, "voltage must have shape (N,)");
        double *om, *th, *cur;
        Out a = new_array({n, 4}, om), b = new_array({n, 4}, th), c = new_array({n}, cur);
        RotorState s;
        for (double& w : s.omega) w = omega0;
        for (std::size_t k = 0; k < n; ++k) {
          const RotorOutput o = propulsion_step(p, s, u.data() + 4 * k, voltage(k), rho, dt);
          for (int i = 0; i < 4; ++i) {
            om[4 * k + i] = s.omega[i];
            th[4 * k + i] = o.thrust[i];
          }
          cur[k] = o.current;
        }
        return nb::make_tuple(a, b, c);
      },
      "Rotor speeds, thrusts (N, 4) and motor current (N,) after each step of dt.");
  m.def("body_drag", [](const PropulsionParams& p, std::array<double, 3> v, double rho) {
    const Eigen::Vector3d f = body_drag(p, Eigen::Vector3d(v[0], v[1], v[2]), rho);
    return std::array<double, 3>{f.x(), f.y(), f.z()};
  });
  m.def(
      "battery_run",
      [](const BatteryParams& p, In1 current, double dt) {
        const std::size_t n = current.shape(0);
        double *v, *soc, *e, *i_out;
        Out a = new_array({n}, v), b = new_array({n}, soc), c = new_array({n}, e), d = new_array({n}, i_out);
        BatteryState s;
        battery_reset(p, s);
        std::size_t k = 0;
        for (; k < n && !s.empty; ++k) {
          battery_step(p, s, current(k), dt);
          v[k] = s.voltage;
          soc[k] = s.soc;
          e[k] = s.energy_J;
          i_out[k] = s.current;
        }
        for (std::size_t j = k; j < n; ++j) v[j] = soc[j] = e[j] = i_out[j] = NAN;
        return nb::make_tuple(a, b, c, d, long(k));
      },
      "Terminal voltage, soc, energy, current (N,) and the steps run before empty.");
  m.def("battery_ocv", [](const BatteryParams& p, double soc) { return battery_ocv(p, soc); });
  m.def("isa_density", [](const AtmosphereParams& a, double h) { return isa_density(a, h); });
  m.def("isa_temperature", [](const AtmosphereParams& a, double h) { return isa_temperature(a, h); });
  m.def("isa_pressure", [](const AtmosphereParams& a, double h) { return isa_pressure(a, h); });
  m.def(
      "wind_run",
      [](const WindParams& p, std::size_t n, double dt, std::uint64_t seed) {
        double* w;
        Out a = new_array({n, 3}, w);
        WindState s;
        wind_reset(p, s, dt, seed);
        for (std::size_t k = 0; k < n; ++k) Eigen::Map<Eigen::Vector3d>(w + 3 * k) = wind_step(p, s);
        return a;
      },
      "Wind in W (N, 3) sampled every dt.");
  m.def(
      "imu_run",
      [](const ImuParams& p, In2 omega_B, In2 f_B, std::uint64_t seed) {
        const std::size_t n = omega_B.shape(0);
        need(omega_B.shape(1) == 3 && f_B.shape(0) == n && f_B.shape(1) == 3, "inputs must be (N, 3)");
        double *g, *a;
        Out go = new_array({n, 3}, g), ao = new_array({n, 3}, a);
        ImuState s;
        imu_reset(p, s, seed);
        for (std::size_t k = 0; k < n; ++k) {
          imu_sample(p, s, Eigen::Vector3d(omega_B.data() + 3 * k), Eigen::Vector3d(f_B.data() + 3 * k));
          Eigen::Map<Eigen::Vector3d>(g + 3 * k) = s.gyro;
          Eigen::Map<Eigen::Vector3d>(a + 3 * k) = s.accel;
        }
        return nb::make_tuple(go, ao);
      },
      "Gyro and accelerometer samples (N, 3), one per IMU period.");
  m.def(
      "radio_run",
      [](const RadioParams& p, long n_ticks, double dt, std::uint64_t seed) {
        RadioState s;
        radio_reset(s, seed, Setpoint{});
        const long every = std::lround(1.0 / (p.rate_hz * dt));
        need(every >= 1, "radio rate above the tick rate");
        double max_delay = 0;
        long last_change = 0;
        for (long k = 0; k < n_ticks; ++k) {
          if (k % every == 0) {
            Setpoint sp;
            sp.yaw = double(k);  // tag: the send tick
            radio_send(p, s, k, dt, sp);
          }
          if (radio_receive(s, k)) {
            max_delay = std::max(max_delay, (k - long(s.current.yaw)) * dt);
            last_change = k;
          }
        }
        (void)last_change;
        nb::dict d;
        d["sent"] = s.sent;
        d["dropped_in_air"] = s.dropped_in_air;
        d["received"] = s.received;
        d["lost_seen"] = s.lost_seen;
        d["late"] = s.late;
        d["in_flight"] = s.size;
        d["max_delay"] = max_delay;
        return d;
      },
      "Run the link alone for n_ticks; counters of both ends.");
  m.def(
      "servo_run",
      [](const ServoParams& p, In1 goal, double voltage, double dt, double inertia, double damping, double theta0) {
        const std::size_t n = goal.shape(0);
        double *th, *om, *tq, *cu;
        Out a = new_array({n}, th), b = new_array({n}, om), c = new_array({n}, tq), d = new_array({n}, cu);
        double theta = theta0, omega = 0;
        const long bus_every = std::max(1L, std::lround(1.0 / (p.bus_rate_hz * dt)));
        double g = goal(0);
        for (std::size_t k = 0; k < n; ++k) {
          if (long(k) % bus_every == 0) g = goal(k);
          const ServoOutput o = servo_torque(p, g, theta, omega, voltage);
          omega += dt * (o.torque - damping * omega) / inertia;  // semi-implicit Euler
          theta += dt * omega;
          th[k] = theta;
          om[k] = omega;
          tq[k] = o.torque;
          cu[k] = o.current;
        }
        return nb::make_tuple(a, b, c, d);
      },
      "Servo driving a pure inertia [kg m^2] with viscous damping [N m s/rad]: theta, omega, torque, current.");
}

}  // namespace dqpb
