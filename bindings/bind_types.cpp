// Bindings of core/include/dq/types.hpp and the shared array helpers.
#include <string>

#include "bindings.hpp"
#include "dq/types.hpp"

namespace dqb {

std::size_t batch_of_vec3(const InArray& a, const char* name) {
  if (a.ndim() < 1 || a.shape(a.ndim() - 1) != 3) {
    std::string shape = "(";
    for (std::size_t k = 0; k < a.ndim(); ++k) shape += std::to_string(a.shape(k)) + (k + 1 < a.ndim() ? ", " : "");
    shape += a.ndim() == 1 ? ",)" : ")";
    throw nb::value_error((std::string(name) + " must have shape (3,) or (N, 3), got " + shape).c_str());
  }
  return a.size() / 3;
}

void check_same_batch(std::size_t n, const InArray& a, const char* name) {
  if (batch_of_vec3(a, name) != n)
    throw nb::value_error((std::string(name) + " must have as many rows as the first argument").c_str());
}

std::size_t rotation_stride(const InArray& R, std::size_t n, const char* name) {
  if (R.size() == 9) return 0;
  if (R.size() == 9 * n) return 9;
  throw nb::value_error((std::string(name) + " must have shape (3, 3) or (N, 3, 3)").c_str());
}

OutArray new_array(const std::vector<std::size_t>& shape, double*& data) {
  std::size_t n = 1;
  for (std::size_t s : shape) n *= s;
  data = new double[n == 0 ? 1 : n];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return OutArray(data, shape.size(), shape.data(), owner);
}

std::vector<std::size_t> shape_with_tail(const InArray& a, std::initializer_list<std::size_t> tail) {
  std::vector<std::size_t> s;
  for (std::size_t k = 0; k + 1 < a.ndim(); ++k) s.push_back(a.shape(k));
  s.insert(s.end(), tail.begin(), tail.end());
  return s;
}

void bind_types(nb::module_& m) {
  nb::enum_<dq::Status>(m, "Status", "Outcome of a core computation.")
      .value("ok", dq::Status::ok)
      .value("invalid_input", dq::Status::invalid_input)
      .value("unreachable", dq::Status::unreachable)
      .value("joint_limit", dq::Status::joint_limit)
      .value("passive_limit", dq::Status::passive_limit)
      .value("singular", dq::Status::singular);
  m.attr("real_is_double") = sizeof(dq::real) == 8;
}

}  // namespace dqb
