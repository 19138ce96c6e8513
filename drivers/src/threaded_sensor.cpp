// ThreadedSensor (threaded_sensor.hpp): the reader thread, the latched
// fault and the lifecycle face shared by the BNO055 and HID sensors.
#include "swingspin/drivers/threaded_sensor.hpp"

#include <utility>

namespace swingspin::drivers {

ThreadedSensor::ThreadedSensor(Clock& clock, std::string name, const StalenessRule& rule) noexcept
    : clock_(clock), name_(std::move(name)), feed_(rule) {}

ThreadedSensor::~ThreadedSensor() {
  stop_reader();
}

void ThreadedSensor::start_streaming(bool own_thread) {
  own_thread_ = own_thread;
  if (latched() != DeviceFault::none || !has_link()) {
    state_.store(DeviceState::fault);
    return;
  }
  state_.store(DeviceState::inactive);
  // Before the thread: from here ages count from now, and the sample from
  // before a reconnect or a pause is forgotten at once (read by other
  // threads meanwhile, it would show as a stale sample).
  feed_.start(clock_.now_s(), period_s_);
  if (own_thread) {
    reader_ = std::jthread([this](const std::stop_token& stop) { run_reader(stop); });
  }
}

void ThreadedSensor::stop_reader() noexcept {
  if (reader_.joinable()) {
    stopping_.store(true, std::memory_order_relaxed);
    reader_.request_stop();
    reader_.join();
    stopping_.store(false, std::memory_order_relaxed);
  }
}

void ThreadedSensor::latch(DeviceFault fault, std::string message) noexcept {
  try {
    const std::lock_guard lock(message_mutex_);
    fault_message_ = name_ + ": " + std::move(message);
  } catch (...) {  // NOLINT(bugprone-empty-catch): the fault itself is what matters
  }
  latched_.store(fault);
  state_.store(DeviceState::fault);
}

void ThreadedSensor::unlatch() {
  {
    const std::lock_guard lock(message_mutex_);
    fault_message_.clear();
  }
  latched_.store(DeviceFault::none);
}

std::optional<OrientationSample> ThreadedSensor::read() noexcept {
  if (fault() != DeviceFault::none) {
    return std::nullopt;
  }
  return feed_.newest();
}

DeviceFault ThreadedSensor::fault() const noexcept {
  const DeviceFault f = latched_.load(std::memory_order_acquire);
  if (f != DeviceFault::none) {
    return f;
  }
  if (state_.load(std::memory_order_relaxed) == DeviceState::reconnecting) {
    return DeviceFault::link_lost;
  }
  return stale() ? DeviceFault::timeout : DeviceFault::none;
}

DeviceState ThreadedSensor::state() const noexcept {
  return state_.load(std::memory_order_relaxed);
}

bool ThreadedSensor::stale() const noexcept {
  return feed_.stale(clock_.now_s());
}

std::optional<double> ThreadedSensor::age_s() const noexcept {
  return feed_.age_s(clock_.now_s());
}

std::optional<OrientationSample> ThreadedSensor::newest() const noexcept {
  return feed_.newest();
}

std::string ThreadedSensor::fault_message() const {
  const std::lock_guard lock(message_mutex_);
  return fault_message_;
}

DeviceStatus ThreadedSensor::status() const {
  DeviceStatus st;
  st.name = name_;
  st.state = state();
  st.fault = fault();
  st.counters = device_counters();
  st.counters.reconnects = reconnects_.load(std::memory_order_relaxed);
  st.last_error = fault_message();
  return st;
}

Status ThreadedSensor::reconnect() {
  const bool thread = own_thread_;
  stop_reader();
  state_.store(DeviceState::reconnecting);
  const auto fail = [this](const Error& e) -> Status {
    if (latched_.load() == DeviceFault::none) {
      latched_.store(DeviceFault::link_lost);
    }
    state_.store(DeviceState::fault);
    return e;
  };
  if (Status s = reopen(); !s) {
    return fail(s.error());
  }
  if (Status s = reconfigure(); !s) {
    return fail(s.error());
  }
  unlatch();
  reconnects_.fetch_add(1, std::memory_order_relaxed);
  start_streaming(thread);
  return {};
}

Status ThreadedSensor::clear_fault() {
  const DeviceFault f = latched();
  if (f == DeviceFault::none && state() != DeviceState::reconnecting) {
    return {};
  }
  if (f == DeviceFault::link_lost || state() == DeviceState::reconnecting || !has_link()) {
    return Error{ErrorCode::invalid_state,
                 name_ + ": the link is lost; reconnect() instead of clear_fault()"};
  }
  const bool thread = own_thread_;
  stop_reader();
  if (Status s = reconfigure(); !s) {
    if (s.error().code == ErrorCode::io) {
      latch(DeviceFault::link_lost, s.error().message);
    }
    return s;
  }
  unlatch();
  start_streaming(thread);
  return {};
}

}  // namespace swingspin::drivers
