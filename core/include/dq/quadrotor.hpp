// Quadrotor airframe parameters and rotor layout (Haberfeld 2017, 3.1).
//
// Body frame B: x forward, y left, z up, origin at the airframe's centre of
// mass (the rigid body that carries the battery, electronics and the Delta's
// servo housings; the arm's moving links are not part of it and act on it
// through the reaction wrench). X configuration, rotors indexed 0..3 (everywhere in
// the code: arrays, MJCF sites rotor_0..rotor_3, log columns), in the order
// the thesis' mixer (3.1.4) implies:
//   rotor 0 front-right (+x, -y), spins CCW seen from above (+z)
//   rotor 1 back-right  (-x, -y), CW
//   rotor 2 back-left   (-x, +y), CCW
//   rotor 3 front-left  (+x, +y), CW
// each at arm_length from the centre on the diagonals. Rotor i's thrust is
// k_F w_i^2 along +z_B and its drag torque on the airframe is
// -spin_i k_Q w_i^2 about z_B (spin_i = +1 for CCW).
#pragma once

#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

struct QuadParams {
  real mass;        // airframe mass incl. battery and servo housings [kg]
  Vec3 inertia;     // principal inertia about the CoM, (Ixx, Iyy, Izz) [kg m^2]
  real arm_length;  // CoM to rotor axis [m]
  real k_F;         // thrust coefficient [N / (rad/s)^2]
  real k_Q;         // drag-torque coefficient [N m / (rad/s)^2]
  real omega_max;   // rotor speed limit at nominal voltage [rad/s]
  real omega_min;   // idle speed when armed [rad/s]
  real motor_tau;   // rotor speed first-order time constant [s]
  Vec3 delta_mount_B;  // Delta base origin (frame D) in B [m]; D axes parallel to B
};

// Position of rotor i (0..3) in B [m] and its spin (+1 CCW, -1 CW).
Vec3 rotor_position(const QuadParams& q, int i);
real rotor_spin(int i);

// invalid_input unless every field is finite and physical (positive masses,
// inertias, lengths, coefficients; 0 <= omega_min < omega_max).
Status validate(const QuadParams& q);

}  // namespace DQ_PRECISION_NS
}  // namespace dq
