// DynamixelBus: the rig's three joints on Dynamixel X-series servos (one
// id each, one Protocol 2.0 bus), behind the ServoBus seam
// (core/include/swingspin/core/seams.hpp). The wire protocol is
// dynamixel_protocol.hpp (ROBOTIS e-Manual, protocol2); the control-table
// addresses are the X-series' (e.g. XM430-W350).
//
// Units: position counts (the rig's servo units for BusKind::dynamixel;
// 4096 a turn), rounded to whole counts on the wire.
//
// Lifecycle (docs/ARCHITECTURE.md):
//  - open(): probes before anything moves. Ping every id (a missing id is an
//    error naming it and its joint); read each servo's Status Return Level
//    (68), Return Delay Time (9, used in the reply deadlines), Operating
//    Mode (11: must be 3, position control; with set_position_mode it is
//    set, but only while torque is off, since it is in EEPROM), Torque
//    Enable (64), position limits (48, 52: the rig's servo range must lie
//    within them, or the servo would ignore goals), Hardware Error Status
//    (70); then one Sync Read of Present Position (132). Then Inactive,
//    torque as found. When a servo reports a hardware error, open()
//    still succeeds but the bus is in Fault (device_error, the bits named in
//    last_error()), so that reboot() can clear it.
//  - activate(hold_units): Sync Read of Present Position (a fresh valid
//    read; hold_units farther than max_activation_jump_units from it are
//    refused: the servos would jump), Sync Write of Goal Position (116) =
//    hold_units read back with a Sync Read of Goal Position, then Sync
//    Write of Torque Enable (64) = 1 read back with a Sync Read of Torque
//    Enable. A Sync Write gets no status, and one the line corrupted is
//    dropped unseen: each is sent again until every servo shows it, at most
//    (1 + retries) x failure_threshold times, an exchange's budget (torque
//    never goes on over a goal a servo missed). Then Active.
//  - write_targets(): one Sync Write of Goal Position (no reply comes);
//    every health_check_every writes a Sync Read of Hardware Error Status
//    checks the link and the servos.
//  - read_positions(): one Sync Read of Present Position (true feedback).
//  - deactivate(): Sync Write of Torque Enable = 0.
//  - A status with the alert bit: Hardware Error Status (70) is read from
//    that servo and the bus latches Fault(device_error), naming the servo,
//    its joint and the bits. Only a reboot clears a hardware error:
//    reboot() (Fault or Inactive) reboots every servo, waits until each
//    answers Ping again, and probes; Inactive with torque off.
//  - A status with an error number (data range, access, ...): the
//    instruction was refused: Fault(rejected_command), named. A CRC error
//    reported by the servo (it received a corrupted instruction) is retried
//    like a bad reply.
//  - Timeouts and bad replies: as ServoLink (servo_link.hpp). A lost link
//    -> Reconnecting; reconnect() re-opens through the opener and probes
//    again, landing in Inactive (never Active). clear_fault(): Fault ->
//    probe -> Inactive (an error if a hardware error persists: reboot()).
//
// Reply deadlines: reply_timeout_s plus the wire time of the request and
// of the replies at `baud`, plus each replying servo's return delay (a
// Sync Read's servos answer one after another).
//
// Threading: one thread. Execution context: open(), reconnect(),
// clear_fault() and reboot() are setup-time (they allocate, and block for
// the probe); activate/deactivate/write_targets/read_positions and the
// accessors are noexcept and allocation-free, with every packet buffer and
// the status parser inside the object (real-time safe; blocking only on
// the bounded I/O timeouts).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rig.hpp"
#include "swingspin/core/seams.hpp"
#include "swingspin/drivers/byte_stream.hpp"
#include "swingspin/drivers/dynamixel_protocol.hpp"
#include "swingspin/drivers/servo_link.hpp"

namespace swingspin::drivers {

struct DynamixelOptions {
  LinkOptions link{};
  /// The bus's baud rate (the transport is opened at it; the servos' Baud
  /// Rate (8) must match), for reply deadlines. 9600..4500000.
  int baud = 57600;
  /// A servo not in position control mode: false refuses it (an error
  /// naming its mode); true writes Operating Mode 3 (EEPROM, kept across
  /// power cycles), only while its torque is off.
  bool set_position_mode = false;
  /// activate() refuses hold_units farther than this (counts) from the
  /// present position of any servo. > 0.
  double max_activation_jump_units = 100.0;
  /// Sync Read of Hardware Error Status after every this many target
  /// writes while Active (1..1000).
  int health_check_every = 10;
  /// How long reboot() waits for the servos to answer Ping again. (0, 30] s.
  double reboot_timeout_s = 2.0;
};

/// What the probe learned about one servo.
struct DynamixelServoInfo {
  std::uint8_t id = 0;
  std::uint16_t model_number = 0;  ///< from Ping (e.g. 1030 = XM430-W350)
  std::uint8_t firmware_version = 0;
  std::uint8_t status_return_level = 2;
  std::uint8_t return_delay_raw = 250;  ///< Return Delay Time, 2 us units
  std::uint8_t operating_mode = 3;
  bool torque_on_at_open = false;
  std::int32_t min_position_limit = 0;
  std::int32_t max_position_limit = 4095;
  std::uint8_t hardware_errors = 0;  ///< Hardware Error Status, last read
  std::int32_t present_position_at_open = 0;
};

class DynamixelBus final : public ServoBus {
 public:
  /// Checks the rig's joints (every joint on BusKind::dynamixel; ids 0..252
  /// and distinct; a finite servo range within int32) and the options,
  /// then probes the servos (see the top of this file). `stream` may be
  /// null when `opener` is given. Errors: out_of_range for the rig, options
  /// or a servo's mode or limits (naming the joint, id and field), timeout
  /// when a servo does not answer, device when one answers with an error
  /// or garbage, io when the link is lost or cannot open. Setup-time.
  static Result<std::unique_ptr<DynamixelBus>> open(const RigDescription& rig,
                                                    std::unique_ptr<ByteStream> stream,
                                                    StreamOpener opener,
                                                    const DynamixelOptions& options = {});

  // --- the ServoBus seam (real-time safe) -------------------------------
  /// Inactive or Active -> Active (see the top of this file). False, with
  /// nothing written, when the state is another, a value is non-finite or
  /// outside its joint's servo range, or farther than
  /// max_activation_jump_units from where the servo stands (counted in
  /// rejected_targets); false when the servos do not confirm torque on
  /// (torque is then turned off again).
  bool activate(const Units& hold_units) noexcept override;
  /// Torque off on every servo. Active -> Inactive; from Inactive or Fault
  /// the command is sent too (the state stays); nothing is sent while
  /// Reconnecting.
  void deactivate() noexcept override;
  /// One Sync Write of Goal Position. False, with nothing written, when not
  /// Active or a value is non-finite or outside its joint's servo range
  /// (by more than 1e-9 counts); false when the write failed or the health
  /// check that followed latched a fault.
  bool write_targets(const Units& units) noexcept override;
  /// Present Position of every servo, in counts; nullopt when not
  /// Inactive/Active or on a failed read (an alert latches Fault).
  [[nodiscard]] std::optional<Units> read_positions() noexcept override;
  [[nodiscard]] bool has_position_feedback() const noexcept override { return true; }
  [[nodiscard]] DeviceState state() const noexcept override { return link_.state(); }
  [[nodiscard]] DeviceFault fault() const noexcept override { return link_.fault(); }

  // --- the seam's lifecycle face (setup-time, never from the tick) -------
  /// Re-opens through the opener and probes; Inactive on success.
  /// invalid_state while Active; device when a hardware error persists
  /// (the bus is then in Fault: reboot()).
  Status reconnect() override;
  /// Fault -> probe -> Inactive. No effect (ok) when Inactive or Active;
  /// invalid_state while Reconnecting (reconnect()); device when a
  /// hardware error persists (reboot()).
  Status clear_fault() override;
  /// "Dynamixel bus on PORT", the link's state, counts and last error.
  [[nodiscard]] DeviceStatus status() const override;

  // --- beyond the seam ----------------------------------------------------
  /// Setup-time: Reboot (0x08) every servo, wait for each to answer Ping
  /// (reboot_timeout_s), probe; Inactive with torque off. From Inactive or
  /// Fault; invalid_state while Active (the limb would drop) or
  /// Reconnecting.
  Status reboot();

  [[nodiscard]] const std::array<DynamixelServoInfo, 3>& servos() const noexcept { return servos_; }
  [[nodiscard]] const ServoLinkCounters& counters() const noexcept { return link_.counters(); }
  /// What went wrong last, for a person (empty when nothing did).
  [[nodiscard]] std::string_view last_error() const noexcept { return link_.last_error(); }
  [[nodiscard]] const DynamixelOptions& options() const noexcept { return options_; }

 private:
  DynamixelBus(const RigDescription& rig, std::unique_ptr<ByteStream> stream, StreamOpener opener,
               const DynamixelOptions& options);

  /// One status reply per expected id.
  struct Reply {
    std::uint8_t error = 0;
    std::uint8_t size = 0;
    std::array<std::uint8_t, 8> data{};
  };

  void encode_fixed_packets() noexcept;
  Status probe();
  Status probe_servo(std::size_t joint);
  Status probe_error(ErrorCode code, const std::string& message);
  /// Sends `request` and collects one status from each of `joints` (by
  /// their ids, in order) into replies_, each with `data_len` parameters.
  /// rejected when a servo answered with an error number. `*wrote` (when
  /// given) is set once the request went out whole.
  Attempt exchange(std::span<const std::uint8_t> request, std::span<const std::size_t> joints,
                   std::size_t data_len, bool* wrote = nullptr) noexcept;
  Attempt read_register(std::size_t joint, std::uint16_t address, std::uint16_t length) noexcept;
  Attempt write_packet(std::span<const std::uint8_t> packet) noexcept;
  [[nodiscard]] double deadline_budget_s(std::size_t request_bytes,
                                         std::span<const std::size_t> joints,
                                         std::size_t data_len) const noexcept;
  bool to_counts(const Units& units, std::array<std::int32_t, 3>* counts) noexcept;
  /// After an exchange over all joints: acts on alert bits and error
  /// numbers; false when it latched a fault.
  bool check_replies(Attempt a, std::span<const std::size_t> joints, const char* what) noexcept;
  void fault_hardware_error(std::size_t joint) noexcept;
  /// Sync Read of Hardware Error Status, after the Sync Write of the
  /// targets in the first `target_bytes` of tx_, in the same write (one
  /// transfer); the targets count in target_writes once written. False
  /// when they were not, or when the bus left Active.
  bool health_check(std::size_t target_bytes) noexcept;
  Status after_probe_state() const;

  ServoLink link_;
  DynamixelOptions options_;
  std::array<std::uint8_t, 3> ids_{};
  std::array<double, 3> min_units_{};
  std::array<double, 3> max_units_{};
  std::array<std::string, 3> joint_names_;
  std::array<DynamixelServoInfo, 3> servos_{};
  static constexpr std::array<std::size_t, 3> kAllJoints = {0, 1, 2};

  dynamixel::StatusParser parser_;
  std::array<Reply, 3> replies_{};
  /// One write of the targets and the health check that may go with them:
  /// a Sync Write of 4 bytes to 3 ids (address, length, 3 x (id + 4)) and
  /// a Sync Read of 3 ids (address, length, 3 ids), at their longest.
  static constexpr std::size_t kTxBytes =
      dynamixel::max_instruction_bytes(4 + 3 * 5) + dynamixel::max_instruction_bytes(4 + 3);
  static_assert(kTxBytes <= 64);
  std::array<std::uint8_t, kTxBytes> tx_{};
  std::array<std::uint8_t, 64> rx_chunk_{};
  std::array<std::uint8_t, 32> sync_read_present_{};
  std::size_t sync_read_present_size_ = 0;
  std::array<std::uint8_t, 32> sync_read_hardware_{};
  std::size_t sync_read_hardware_size_ = 0;
  std::array<std::uint8_t, 32> sync_read_torque_{};
  std::size_t sync_read_torque_size_ = 0;
  std::array<std::uint8_t, 32> sync_read_goal_{};
  std::size_t sync_read_goal_size_ = 0;
  std::array<std::uint8_t, 32> torque_on_{};
  std::size_t torque_on_size_ = 0;
  std::array<std::uint8_t, 32> torque_off_{};
  std::size_t torque_off_size_ = 0;
  std::array<std::array<std::uint8_t, 16>, 3> read_hardware_{};
  std::size_t read_hardware_size_ = 0;
};

}  // namespace swingspin::drivers
