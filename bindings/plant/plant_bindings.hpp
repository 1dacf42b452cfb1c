// Registration functions of the nanobind module deltaquad._plant (the simulated
// world), one per group of plant headers, and helpers shared by them.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <cstring>
#include <vector>

namespace dqpb {

namespace nb = nanobind;

using In1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<nb::numpy, double>;

// A new float64 numpy array of the given shape owning a zeroed buffer; `data` points into it.
inline Out new_array(std::initializer_list<std::size_t> shape, double*& data) {
  std::size_t n = 1;
  for (std::size_t s : shape) n *= s;
  data = new double[n == 0 ? 1 : n]();
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return Out(data, shape.size(), shape.begin(), owner);
}

void bind_plant_params(nb::module_& m);
void bind_plant_models(nb::module_& m);
void bind_plant_sim(nb::module_& m);

}  // namespace dqpb
