// Preallocated columnar log buffers: one stream per signal group, each at its
// own period (in physics ticks). Rows are appended in the stepping loop and
// taken (copied out and cleared) by Python between chunks; the capacity is
// set at setup, so the loop never allocates.
#pragma once

#include <string>
#include <vector>

namespace dqp {

struct LogStream {
  std::string name;
  std::vector<std::string> columns;
  long every = 1;  // ticks between rows (0: on event)
  std::vector<double> data;  // row-major, capacity rows x columns
  long rows = 0, capacity = 0, dropped = 0;

  void reserve(long cap) {
    capacity = cap;
    data.assign(std::size_t(cap) * columns.size(), 0.0);
    rows = 0;
  }
  // Pointer to a new row (nullptr, counted, if full).
  double* push() {
    if (rows >= capacity) {
      ++dropped;
      return nullptr;
    }
    return data.data() + std::size_t(rows++) * columns.size();
  }
};

}  // namespace dqp
