#include "dq/types.hpp"

namespace dq {
inline namespace DQ_PRECISION_NS {

const char* status_name(Status s) {
  switch (s) {
    case Status::ok: return "ok";
    case Status::invalid_input: return "invalid_input";
    case Status::unreachable: return "unreachable";
    case Status::joint_limit: return "joint_limit";
    case Status::passive_limit: return "passive_limit";
    case Status::singular: return "singular";
  }
  return "unknown";
}

}  // namespace DQ_PRECISION_NS
}  // namespace dq
