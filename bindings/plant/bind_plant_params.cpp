// Parameter structs of plant/include/dqp/*.hpp, bound field by field (the
// frozen dataclass mirrors in deltaquad.sim set them).
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>

#include <array>
#include <iterator>

#include "dqp/sim.hpp"
#include "plant_bindings.hpp"

namespace dqpb {

template <class C, std::size_t N>
void array_field(nb::class_<C>& c, const char* name, double (C::*member)[N]) {
  c.def_prop_rw(
      name,
      [member](const C& self) {
        std::array<double, N> a;
        for (std::size_t i = 0; i < N; ++i) a[i] = (self.*member)[i];
        return a;
      },
      [member](C& self, const std::array<double, N>& a) {
        for (std::size_t i = 0; i < N; ++i) (self.*member)[i] = a[i];
      });
}

void bind_plant_params(nb::module_& m) {
  using namespace dqp;
  {
    nb::class_<PropulsionParams> c(m, "PropulsionParams");
    c.def(nb::init<>())
        .def_rw("k_F", &PropulsionParams::k_F)
        .def_rw("k_Q", &PropulsionParams::k_Q)
        .def_rw("rho_ref", &PropulsionParams::rho_ref)
        .def_rw("motor_tau", &PropulsionParams::motor_tau)
        .def_rw("omega_min", &PropulsionParams::omega_min)
        .def_rw("omega_max", &PropulsionParams::omega_max)
        .def_rw("v_nominal", &PropulsionParams::v_nominal)
        .def_rw("efficiency", &PropulsionParams::efficiency);
    array_field(c, "drag_area", &PropulsionParams::drag_area);
  }
  {
    nb::class_<BatteryParams> c(m, "BatteryParams");
    c.def(nb::init<>())
        .def_rw("cells", &BatteryParams::cells)
        .def_rw("capacity_Ah", &BatteryParams::capacity_Ah)
        .def_rw("resistance", &BatteryParams::resistance)
        .def_rw("soc_initial", &BatteryParams::soc_initial)
        .def_rw("v_cutoff_cell", &BatteryParams::v_cutoff_cell)
        .def_rw("hold_time", &BatteryParams::hold_time)
        .def_rw("avionics_current", &BatteryParams::avionics_current);
    array_field(c, "ocv", &BatteryParams::ocv);
  }
  nb::class_<AtmosphereParams>(m, "AtmosphereParams")
      .def(nb::init<>())
      .def_rw("field_elevation", &AtmosphereParams::field_elevation)
      .def_rw("temperature_offset", &AtmosphereParams::temperature_offset);
  {
    nb::class_<WindParams> c(m, "WindParams");
    c.def(nb::init<>()).def_rw("airspeed_floor", &WindParams::airspeed_floor);
    array_field(c, "mean", &WindParams::mean);
    array_field(c, "sigma", &WindParams::sigma);
    array_field(c, "length_scale", &WindParams::length_scale);
  }
  nb::class_<InertialAxisParams>(m, "InertialAxisParams")
      .def(nb::init<>())
      .def_rw("noise_density", &InertialAxisParams::noise_density)
      .def_rw("bias_random_walk", &InertialAxisParams::bias_random_walk)
      .def_rw("bias_initial", &InertialAxisParams::bias_initial)
      .def_rw("quantum", &InertialAxisParams::quantum)
      .def_rw("range", &InertialAxisParams::range);
  nb::class_<ImuParams>(m, "ImuParams")
      .def(nb::init<>())
      .def_rw("gyro", &ImuParams::gyro)
      .def_rw("accel", &ImuParams::accel)
      .def_rw("rate_hz", &ImuParams::rate_hz);
  nb::class_<MocapParams>(m, "MocapParams")
      .def(nb::init<>())
      .def_rw("rate_hz", &MocapParams::rate_hz)
      .def_rw("latency", &MocapParams::latency)
      .def_rw("position_noise", &MocapParams::position_noise)
      .def_rw("attitude_noise", &MocapParams::attitude_noise);
  nb::class_<EstimatorParams>(m, "EstimatorParams")
      .def(nb::init<>())
      .def_rw("k_p", &EstimatorParams::k_p)
      .def_rw("k_v", &EstimatorParams::k_v)
      .def_rw("k_q", &EstimatorParams::k_q)
      .def_rw("k_b", &EstimatorParams::k_b);
  nb::class_<RadioParams>(m, "RadioParams")
      .def(nb::init<>())
      .def_rw("rate_hz", &RadioParams::rate_hz)
      .def_rw("latency", &RadioParams::latency)
      .def_rw("jitter", &RadioParams::jitter)
      .def_rw("loss", &RadioParams::loss);
  nb::class_<ServoParams>(m, "ServoParams")
      .def(nb::init<>())
      .def_rw("stall_torque", &ServoParams::stall_torque)
      .def_rw("no_load_speed", &ServoParams::no_load_speed)
      .def_rw("stall_current", &ServoParams::stall_current)
      .def_rw("idle_current", &ServoParams::idle_current)
      .def_rw("v_ref", &ServoParams::v_ref)
      .def_rw("resolution", &ServoParams::resolution)
      .def_rw("compliance_margin", &ServoParams::compliance_margin)
      .def_rw("compliance_slope", &ServoParams::compliance_slope)
      .def_rw("punch", &ServoParams::punch)
      .def_rw("torque_limit", &ServoParams::torque_limit)
      .def_rw("bus_rate_hz", &ServoParams::bus_rate_hz)
      .def_rw("load_full_scale", &ServoParams::load_full_scale)
      .def_rw("load_noise", &ServoParams::load_noise)
      .def_rw("read_load", &ServoParams::read_load);
  {
    nb::class_<SimConfig> c(m, "SimConfig");
    c.def(nb::init<>())
        .def_rw("seed", &SimConfig::seed)
        .def_rw("airframe_body", &SimConfig::airframe_body)
        .def_rw("imu_site", &SimConfig::imu_site)
        .def_rw("n_servos", &SimConfig::n_servos)
        .def_rw("payload_eq", &SimConfig::payload_eq)
        .def_rw("payload_body", &SimConfig::payload_body)
        .def_rw("gripper_actuator", &SimConfig::gripper_actuator)
        .def_rw("imu_every", &SimConfig::imu_every)
        .def_rw("ctrl_every", &SimConfig::ctrl_every)
        .def_rw("mocap_every", &SimConfig::mocap_every)
        .def_rw("radio_every", &SimConfig::radio_every)
        .def_rw("bus_every", &SimConfig::bus_every)
        .def_rw("mocap_latency_ticks", &SimConfig::mocap_latency_ticks)
        .def_rw("perfect_sensors", &SimConfig::perfect_sensors)
        .def_rw("contact_gate", &SimConfig::contact_gate)
        .def_rw("crash_height", &SimConfig::crash_height)
        .def_rw("max_tilt", &SimConfig::max_tilt)
        .def_rw("overload_altitude_loss", &SimConfig::overload_altitude_loss)
        .def_rw("overload_time", &SimConfig::overload_time)
        .def_rw("profile", &SimConfig::profile)
        .def_rw("arm_force_adr", &SimConfig::arm_force_adr)
        .def_rw("arm_torque_adr", &SimConfig::arm_torque_adr)
        .def_rw("arm_site", &SimConfig::arm_site)
        .def_rw("ee_site", &SimConfig::ee_site)
        .def_rw("dist_tick", &SimConfig::dist_tick)
        .def_rw("dist_end_tick", &SimConfig::dist_end_tick)
        .def_rw("preview_horizon", &SimConfig::preview_horizon)
        .def_rw("feedback_latency_ticks", &SimConfig::feedback_latency_ticks)
        .def_rw("ideal_servo_omega", &SimConfig::ideal_servo_omega);
    array_field(c, "dist_torque_B", &SimConfig::dist_torque_B);
    array_field(c, "rotor_spin", &SimConfig::rotor_spin);
    c.def_prop_rw(
        "rotor_pos_B",
        [](const SimConfig& s) {
          std::array<double, 12> a;
          std::memcpy(a.data(), s.rotor_pos_B, sizeof(a));
          return a;
        },
        [](SimConfig& s, const std::array<double, 12>& a) { std::memcpy(s.rotor_pos_B, a.data(), sizeof(a)); });
    c.def_prop_rw(
        "servo_qpos", [](const SimConfig& s) { return std::array<int, 3>{s.servo_qpos[0], s.servo_qpos[1], s.servo_qpos[2]}; },
        [](SimConfig& s, const std::array<int, 3>& a) { for (int i = 0; i < 3; ++i) s.servo_qpos[i] = a[i]; });
    c.def_prop_rw(
        "servo_dof", [](const SimConfig& s) { return std::array<int, 3>{s.servo_dof[0], s.servo_dof[1], s.servo_dof[2]}; },
        [](SimConfig& s, const std::array<int, 3>& a) { for (int i = 0; i < 3; ++i) s.servo_dof[i] = a[i]; });
    c.def_prop_rw(
        "log_every", [](const SimConfig& s) { return std::array<long, 4>{s.log_every[0], s.log_every[1], s.log_every[2], s.log_every[3]}; },
        [](SimConfig& s, const std::array<long, 4>& a) { for (int i = 0; i < 4; ++i) s.log_every[i] = a[i]; });
  }
  m.attr("CONTROLLER_INPUT_SIZE") = kControllerInputSize;
  m.attr("CONTROLLER_OUTPUT_SIZE") = kControllerOutputSize;
  // {name: (offset, size)} in doubles, in the structs' order
  auto fields = [](const FieldLayout* f, std::size_t n) {
    nb::dict d;
    for (std::size_t i = 0; i < n; ++i) d[f[i].name] = nb::make_tuple(f[i].offset, f[i].size);
    return d;
  };
  m.attr("CONTROLLER_INPUT_FIELDS") = fields(kControllerInputFields, std::size(kControllerInputFields));
  m.attr("CONTROLLER_OUTPUT_FIELDS") = fields(kControllerOutputFields, std::size(kControllerOutputFields));
  m.attr("SETPOINT_SIZE") = int(sizeof(Setpoint) / sizeof(double));
}

}  // namespace dqpb
