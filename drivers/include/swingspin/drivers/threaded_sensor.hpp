// ThreadedSensor: what the BNO055 and HID orientation sensors share behind
// the OrientationSensor seam: a reader thread of their own that publishes
// samples to an OrientationFeed (sensor_reader.hpp: the newest sample, its
// age, the staleness rule), the latched fault with its message for a
// person, the device state, and the lifecycle face (reconnect,
// clear_fault, status) around the two things each sensor does its own way:
// reopening its link and setting the device up.
//
// Faults: fault() is the latched fault (link_lost, device_error), else
// link_lost while Reconnecting, else timeout while stale() (no new sample,
// or a frozen output, for stale_after_periods periods), else none. read()
// gives the newest sample while fault() is none, nullopt otherwise: a
// stale sample is never handed out as current (newest() gives it for
// diagnostics). state() is Inactive while streaming (a sensor commands
// nothing: it has no Active), Fault while a fault is latched, Reconnecting
// during reconnect().
//
// The lifecycle face:
//  - reconnect(): stops the reader, reopens the link (reopen()), sets the
//    device up (reconfigure()) and restarts the reader; the latched fault
//    clears on success. On failure the sensor stays in Fault with
//    link_lost (unless another fault was latched) and reconnect() may be
//    called again.
//  - clear_fault(): ok with nothing done when no fault is latched
//    (staleness ends by itself when samples come); invalid_state while the
//    link is lost (reconnect() instead); otherwise the reader stops, the
//    device is set up again on the link it has (reconfigure()) and the
//    reader restarts; a failure keeps the fault (link_lost when the error
//    was the link's).
//
// For a derived sensor: its destructor must call stop_reader() before its
// own members go (the reader thread runs the derived run_reader()).
//
// Threading: read(), fault(), state(), stale(), age_s(), newest() may be
// called from any thread, concurrently with the reader; they are noexcept,
// allocation-free and lock-free (real-time safe). reconnect(),
// clear_fault(), status(), fault_message() and the destructor are
// setup-time (they allocate, block, and take the message's mutex) and must
// not run concurrently with each other (one controlling thread).
// Lifetimes: the clock must outlive the sensor.
#pragma once

#include <atomic>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>

#include "swingspin/core/result.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/sensor_reader.hpp"

namespace swingspin::drivers {

class ThreadedSensor : public OrientationSensor {
 public:
  ThreadedSensor(const ThreadedSensor&) = delete;
  ThreadedSensor& operator=(const ThreadedSensor&) = delete;
  ThreadedSensor(ThreadedSensor&&) = delete;
  ThreadedSensor& operator=(ThreadedSensor&&) = delete;
  ~ThreadedSensor() override;

  // --- real-time safe, any thread -------------------------------------------
  [[nodiscard]] std::optional<OrientationSample> read() noexcept override;
  [[nodiscard]] DeviceFault fault() const noexcept override;
  [[nodiscard]] DeviceState state() const noexcept override;
  [[nodiscard]] bool stale() const noexcept;
  /// Seconds since the newest sample arrived (since streaming began, before
  /// the first); nullopt while not streaming.
  [[nodiscard]] std::optional<double> age_s() const noexcept;
  /// The newest sample whatever its age or the fault.
  [[nodiscard]] std::optional<OrientationSample> newest() const noexcept;
  /// The sample period the staleness rule counts in.
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  /// "bno055 on /dev/ttyUSB0", "HID sensor /dev/hidraw3".
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

  // --- the lifecycle face: setup-time -----------------------------------------
  Status reconnect() override;
  Status clear_fault() override;
  /// The name, state, fault, counts (the sensor's own, device_counters())
  /// and the latched fault's message.
  [[nodiscard]] DeviceStatus status() const override;
  /// The latched fault's detail for a person (empty when none).
  [[nodiscard]] std::string fault_message() const;

 protected:
  ThreadedSensor(Clock& clock, std::string name, const StalenessRule& rule) noexcept;

  /// The reader's loop, on its own thread: runs until `stop` is requested
  /// or a fault is latched (latch()).
  virtual void run_reader(const std::stop_token& stop) noexcept = 0;
  /// Replaces the link with a new one from the sensor's opener. Errors
  /// name the sensor. Setup-time.
  virtual Status reopen() = 0;
  /// Sets the device up on its link as the sensor's open did (and sets
  /// period_s() when the device decides it). Setup-time.
  virtual Status reconfigure() = 0;
  /// The sensor's counts for status(). Any thread.
  [[nodiscard]] virtual DeviceCounters device_counters() const noexcept = 0;
  /// Whether the link is there to be used (false once it is gone).
  [[nodiscard]] virtual bool has_link() const noexcept = 0;

  /// Streaming (re)starts: ages count from now, the previous sample is
  /// forgotten, the state is Inactive; with `own_thread` the reader thread
  /// starts (else the caller polls). While a fault is latched it does not
  /// start: the state is Fault.
  void start_streaming(bool own_thread);
  /// Stops and joins the reader thread (no effect when none runs). While
  /// it stops, stopping() is true (a reader gives up its retries).
  void stop_reader() noexcept;
  [[nodiscard]] bool stopping() const noexcept { return stopping_.load(std::memory_order_relaxed); }
  /// Latches `fault` with its message (prefixed with the name): the reader
  /// stops publishing; read() gives nothing. From the reader thread or
  /// setup-time.
  void latch(DeviceFault fault, std::string message) noexcept;
  /// Clears the latched fault and its message. Setup-time.
  void unlatch();
  [[nodiscard]] DeviceFault latched() const noexcept {
    return latched_.load(std::memory_order_acquire);
  }
  void set_period_s(double period_s) noexcept { period_s_ = period_s; }
  [[nodiscard]] OrientationFeed& feed() noexcept { return feed_; }
  [[nodiscard]] Clock& clock() const noexcept { return clock_; }
  /// Whether start_streaming() started a thread the last time.
  [[nodiscard]] bool own_thread() const noexcept { return own_thread_; }

 private:
  std::atomic<std::uint64_t> reconnects_{0};
  Clock& clock_;
  std::string name_;
  double period_s_ = 0.1;
  OrientationFeed feed_;
  bool own_thread_ = true;
  std::atomic<DeviceFault> latched_{DeviceFault::none};
  std::atomic<DeviceState> state_{DeviceState::unconfigured};
  std::atomic<bool> stopping_{false};  ///< a stop waits for the reader: no more retries
  mutable std::mutex message_mutex_;   ///< guards fault_message_ (never taken by read())
  std::string fault_message_;
  std::jthread reader_;  ///< last: stopped and joined before the rest goes
};

}  // namespace swingspin::drivers
