// Registration functions of the nanobind module deltaquad._core, one per core
// header, plus small helpers shared by the binding files.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include "dq/types.hpp"

#include <cstddef>
#include <limits>
#include <string>
#include <algorithm>
#include <thread>
#include <vector>

namespace dqb {

namespace nb = nanobind;
using namespace nb::literals;

// Read-only float64 input of any shape, C-contiguous on the CPU (nanobind
// converts other dtypes and layouts on the way in).
using InArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using OutArray = nb::ndarray<nb::numpy, double>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline dq::Vec3 load3(const double* p) { return dq::Vec3(p[0], p[1], p[2]); }
inline void store3(double* p, const dq::Vec3& v) {
  p[0] = v[0];
  p[1] = v[1];
  p[2] = v[2];
}

// The first failed point of a batch and how many failed: the binding
// functions return (first, code, n) after their arrays, first = -1 if none.
struct StatusTally {
  long first = -1;
  int code = 0;
  long n = 0;
  void add(std::size_t k, dq::Status s) {
    if (s == dq::Status::ok) return;
    if (first < 0) {
      first = static_cast<long>(k);
      code = static_cast<int>(s);
    }
    ++n;
  }
};

// Number of points of an (..., 3) array; raises ValueError naming the shape.
std::size_t batch_of_vec3(const InArray& a, const char* name);

// ValueError unless `a` has n rows of 3 (the batch of the first argument).
void check_same_batch(std::size_t n, const InArray& a, const char* name);

// Rotation matrices given as one (3, 3) for the whole batch or (N, 3, 3): the
// stride in doubles between points (0 or 9); ValueError naming the shape else.
std::size_t rotation_stride(const InArray& R, std::size_t n, const char* name);
inline dq::Mat3 load_mat3(const double* r) {
  dq::Mat3 R;
  R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
  return R;
}

// A new float64 numpy array with the given shape, owning its buffer.
OutArray new_array(const std::vector<std::size_t>& shape, double*& data);
// Shape of `a` with its last axis replaced by `tail`.
std::vector<std::size_t> shape_with_tail(const InArray& a, std::initializer_list<std::size_t> tail);

// Run fn(begin, end) over [0, n) split across up to 2 threads with the GIL
// released; small batches run inline, holding the GIL (cheaper than releasing).
template <class Fn>
void parallel_for(std::size_t n, Fn&& fn);

void bind_types(nb::module_& m);
void bind_delta_kinematics(nb::module_& m);
void bind_delta_dynamics(nb::module_& m);
void bind_serial_arm(nb::module_& m);
void bind_quadrotor(nb::module_& m);

}  // namespace dqb

namespace dqb {
template <class Fn>
void parallel_for(std::size_t n, Fn&& fn) {
  constexpr std::size_t kMinPerThread = 16384;
  static const unsigned hw = std::thread::hardware_concurrency();  // a syscall: ask once
  const std::size_t threads = std::min<std::size_t>(hw == 0 ? 1 : std::min(hw, 2u), n / kMinPerThread);
  if (threads <= 1) {
    fn(std::size_t(0), n);
    return;
  }
  nb::gil_scoped_release release;
  const std::size_t mid = n / 2;
  std::thread t([&] { fn(mid, n); });
  fn(std::size_t(0), mid);
  t.join();
}
}  // namespace dqb

#include <array>
#include <nanobind/stl/array.h>

namespace dqb {
// A C-array member T (C::*)[N] as a read/write property holding a list of copies.
template <class C, class T, std::size_t N, class Cls>
void def_array(Cls& cls, const char* name, T (C::*m)[N]) {
  cls.def_prop_rw(
      name,
      [m](const C& c) {
        std::array<T, N> a;
        for (std::size_t i = 0; i < N; ++i) a[i] = (c.*m)[i];
        return a;
      },
      [m](C& c, const std::array<T, N>& a) {
        for (std::size_t i = 0; i < N; ++i) (c.*m)[i] = a[i];
      });
}
void bind_pid(nb::module_& m);
void bind_attitude_control(nb::module_& m);
void bind_position_control(nb::module_& m);
void bind_mixer(nb::module_& m);
void bind_l1_adaptive(nb::module_& m);
void bind_servo_model(nb::module_& m);
void bind_ctf(nb::module_& m);
void bind_ee_hold(nb::module_& m);
void bind_flight_controller(nb::module_& m);
void bind_firmware(nb::module_& m);
}  // namespace dqb
