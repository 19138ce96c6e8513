#include "swingspin/core/error.hpp"

namespace swingspin {

std::string_view to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::parse:
      return "parse";
    case ErrorCode::non_finite:
      return "non_finite";
    case ErrorCode::zero_length:
      return "zero_length";
    case ErrorCode::coplanar_frame:
      return "coplanar_frame";
    case ErrorCode::reflection:
      return "reflection";
    case ErrorCode::unknown_axis:
      return "unknown_axis";
    case ErrorCode::not_unit:
      return "not_unit";
    case ErrorCode::duplicate_name:
      return "duplicate_name";
    case ErrorCode::not_found:
      return "not_found";
    case ErrorCode::not_rotation:
      return "not_rotation";
    case ErrorCode::out_of_range:
      return "out_of_range";
    case ErrorCode::unreachable:
      return "unreachable";
    case ErrorCode::io:
      return "io";
    case ErrorCode::timeout:
      return "timeout";
    case ErrorCode::device:
      return "device";
    case ErrorCode::invalid_state:
      return "invalid_state";
    case ErrorCode::usage:
      return "usage";
    case ErrorCode::device_config:
      return "device_config";
    case ErrorCode::unsupported:
      return "unsupported";
  }
  return "unknown";
}

}  // namespace swingspin
