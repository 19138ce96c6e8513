#include "swingspin/core/seams.hpp"

namespace swingspin {

std::string_view to_string(DeviceState state) noexcept {
  switch (state) {
    case DeviceState::unconfigured:
      return "unconfigured";
    case DeviceState::inactive:
      return "inactive";
    case DeviceState::active:
      return "active";
    case DeviceState::fault:
      return "fault";
    case DeviceState::reconnecting:
      return "reconnecting";
  }
  return "unknown";
}

std::string_view to_string(DeviceFault fault) noexcept {
  switch (fault) {
    case DeviceFault::none:
      return "none";
    case DeviceFault::link_lost:
      return "link_lost";
    case DeviceFault::timeout:
      return "timeout";
    case DeviceFault::bad_reply:
      return "bad_reply";
    case DeviceFault::device_error:
      return "device_error";
    case DeviceFault::rejected_command:
      return "rejected_command";
  }
  return "unknown";
}

// --- ServoBus: the lifecycle face's defaults ------------------------------------

Status ServoBus::reconnect() {
  const DeviceState s = state();
  if (s == DeviceState::inactive || s == DeviceState::active) {
    return {};
  }
  return Error{ErrorCode::unsupported, status().name + ": it has no link to reopen (state " +
                                           std::string(to_string(s)) + ")"};
}

Status ServoBus::clear_fault() {
  if (state() != DeviceState::fault) {
    return {};
  }
  return Error{ErrorCode::unsupported, status().name + ": its fault (" +
                                           std::string(to_string(fault())) + ") cannot be cleared"};
}

DeviceStatus ServoBus::status() const {
  DeviceStatus st;
  st.name = "servo bus";
  st.state = state();
  st.fault = fault();
  return st;
}

Status ServoBus::recover() {
  switch (state()) {
    case DeviceState::inactive:
    case DeviceState::active:
      return {};
    case DeviceState::fault:
      return clear_fault();
    case DeviceState::unconfigured:
    case DeviceState::reconnecting:
      break;
  }
  return reconnect();
}

// --- OrientationSensor: the lifecycle face's defaults ----------------------------

DeviceState OrientationSensor::state() const noexcept {
  return fault() == DeviceFault::none ? DeviceState::inactive : DeviceState::fault;
}

Status OrientationSensor::reconnect() {
  return clear_fault();
}

Status OrientationSensor::clear_fault() {
  if (state() != DeviceState::fault) {
    return {};
  }
  return Error{ErrorCode::unsupported, status().name + ": its fault (" +
                                           std::string(to_string(fault())) + ") cannot be cleared"};
}

DeviceStatus OrientationSensor::status() const {
  DeviceStatus st;
  st.name = "orientation sensor";
  st.state = state();
  st.fault = fault();
  return st;
}

Status OrientationSensor::recover() {
  const DeviceState s = state();
  if (s == DeviceState::reconnecting || fault() == DeviceFault::link_lost) {
    return reconnect();
  }
  if (s == DeviceState::fault) {
    return clear_fault();
  }
  return {};
}

}  // namespace swingspin
