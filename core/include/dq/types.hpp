// deltaquad flight core: scalar type, fixed-size vector aliases, status codes.
//
// dq::real is double on the host and float on the microcontroller (build with
// DQ_REAL_FLOAT). Each precision gets its own inline namespace so that both
// can link into one binary without clashing symbols.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>

#if defined(DQ_REAL_FLOAT)
#define DQ_PRECISION_NS f32
#else
#define DQ_PRECISION_NS f64
#endif

// Init-time code (parameter checks, construction, resets): marked cold, which GCC and
// Clang optimise for size and keep apart from the step's code.
#if defined(__GNUC__)
#define DQ_COLD __attribute__((cold))
#else
#define DQ_COLD
#endif

namespace dq {
inline namespace DQ_PRECISION_NS {

#if defined(DQ_REAL_FLOAT)
using real = float;
#else
using real = double;
#endif

using Vec2 = Eigen::Matrix<real, 2, 1>;
using Vec3 = Eigen::Matrix<real, 3, 1>;
using Vec4 = Eigen::Matrix<real, 4, 1>;
using Mat3 = Eigen::Matrix<real, 3, 3>;
using Mat4 = Eigen::Matrix<real, 4, 4>;

constexpr real kPi = real(3.14159265358979323846);
constexpr real kEps = std::numeric_limits<real>::epsilon();
// |g| of the world the vehicle flies in and of the controller's model [m/s^2]
// (MuJoCo's default gravity; gravity_W = (0, 0, -kGravity)).
constexpr real kGravity = real(9.81);
// Standard gravity, the unit "g" (sensor ranges, kilogram-force) [m/s^2].
constexpr real kStandardGravity = real(9.80665);

// Outcome of a core computation. Functions never throw; they return one of
// these and leave their outputs in a defined state (see each function).
enum class Status : std::uint8_t {
  ok = 0,
  invalid_input = 1,   // non-finite or out-of-domain argument
  unreachable = 2,     // no real solution (outside the arm's reach)
  joint_limit = 3,     // actuated joint outside [theta_min, theta_max]
  passive_limit = 4,   // passive joint swing beyond its travel
  singular = 5,        // configuration too close to a singularity
};

// Stable, human-readable name of a status ("ok", "unreachable", ...).
const char* status_name(Status s);

inline bool is_finite(const Vec3& v) { return v.allFinite(); }

}  // namespace DQ_PRECISION_NS
}  // namespace dq
