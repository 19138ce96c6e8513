// DynamixelDevice: a simulated bus of ROBOTIS Dynamixel X-series servos
// (XL430-W250, firmware 46 by default) on the wire, speaking Protocol 2.0
// byte for byte as the ROBOTIS e-Manual ("DYNAMIXEL Protocol 2.0"; the
// "XL430-W250" control table) gives it:
//  - packets ("Instruction Packet", "Status Packet"): header FF FF FD,
//    reserved 00, id, length (LE, the bytes after it), instruction,
//    parameters, CRC-16 (LE); byte stuffing (FF FF FD -> FF FF FD FD in
//    the instruction and parameters, counted in the length);
//  - CRC-16 ("CRC"): polynomial 0x8005, initial 0, not reflected, over the
//    packet from the header through the last (stuffed) parameter;
//  - instructions Ping, Read, Write, Reg Write, Action, Factory Reset,
//    Reboot, Clear, Control Table Backup, Sync Read, Sync Write, Fast Sync
//    Read, Bulk Read, Bulk Write, Fast Bulk Read, with the broadcast id 0xFE (Ping: every servo
//    answers in id order; Sync and Bulk Read: in the order the packet lists them); each status
//    after the servo's Return Delay Time (item 9, 2 us units), a servo's status after the previous
//    servo's;
//  - the status error byte: 0x01 result fail, 0x02 instruction, 0x03 CRC,
//    0x04 data range, 0x05 data length, 0x06 data limit, 0x07 access, and
//    the alert bit 0x80 whenever Hardware Error Status (70) is not zero;
//  - Status Return Level (68): 0 answers Ping only, 1 Ping and reads, 2
//    every instruction (never to the broadcast id).
//
// Packets are never acted on unless whole and CRC-correct. Bytes before a
// header are discarded; a packet whose CRC does not match is rejected
// (answered with error 0x03 when its id is one of this bus's servos, as
// the e-Manual's CRC error says) and the parser resynchronises one byte
// after its header, so a valid packet hidden behind a corrupted length is
// still found; an unfinished packet is dropped after packet_timeout_s
// without a byte.
//
// Firmware-dependent rules follow `firmware_version` (46 by default):
//  - Factory Reset ("Factory Reset (0x06)"): options 0xFF (all), 0x01 (all
//    but the ID), 0x02 (all but ID and Baud Rate); the servo then reboots.
//    On firmware 42 and later a broadcast Factory Reset with 0xFF is not
//    executed (the e-Manual's warning: a bus cannot lose every address at
//    once); before 42 it is.
//  - Clear ("Clear (0x10)", firmware 42 and later): 01 44 58 4C 22 resets
//    the multi-turn part of Present Position, leaving it within one
//    rotation (0..4095); refused with Result Fail while the servo moves.
//    Any other option: Data Range; another parameter count: Data Length
//    (the e-Manual names no error for those: the model's choice). When it
//    is accepted with torque on, Goal Position moves by the same whole
//    turns so that the servo does not spin (an assumption).
//  - Control Table Backup ("Control Table Backup (0x20)", firmware 45 and
//    later): 01 43 54 52 4C stores, 02 43 54 52 4C restores (then reboots)
//    EEPROM, the gains, Profile Acceleration and Velocity and the Indirect
//    Addresses; only with torque off (else Result Fail); a restore without
//    a backup is a Result Fail (an assumption). Backup Ready (147) reads 1
//    once a backup exists. Startup Configuration (60): bit 0 starts with
//    torque on, bit 1 restores the backed-up RAM items at boot.
//  - Before those versions these instructions get Instruction Error.
//
// Writes (Write, Reg Write + Action, Sync Write, Bulk Write) are all or
// nothing: each item must be written whole (else 0x05 data length),
// exist and be writable (else 0x07 access: also the EEPROM area, below
// address 64, while Torque Enable is on), hold a value within its range
// (else 0x04 data range; Goal PWM within +-PWM Limit (36), Goal Velocity
// within +-Velocity Limit (44)). Operating Mode takes only the XL430's
// modes 1, 3, 4 and 16 (e-Manual, XL430-W250, Operating Mode(11)): any
// other value is a 0x04 data range error; a change of mode sets Profile
// Acceleration and Velocity to 0 and Goal PWM to PWM Limit. Goal Position
// outside Min/Max Position Limit in position mode (3) is a 0x06 data limit
// error and is not applied; Torque Enable = 1 while a shutdown error is
// latched is refused with 0x01 result fail (until Reboot).
//
// The control table is the XL430-W250's, addresses 0..661: EEPROM 0..63,
// RAM 64..147 (Backup Ready at 147), Indirect Address 1..28 at 168..223
// with Indirect Data 1..28 at 224..251, Indirect Address 29..56 at
// 578..633 with Indirect Data 29..56 at 634..661 ("Indirect Address,
// Indirect Data"). Indirect Data n is the byte at the address Indirect
// Address n holds (64..661, RAM only), with that item's size, range and
// access: a write through indirect bytes must cover the target item whole
// and obeys its rules; reads give the target's bytes. An indirect address
// that points at an Indirect Data byte (as each does by default, its own)
// reaches that byte's storage, one level deep. Reads may span gaps in the
// table (they read 0); a read past 661 is an Access error with no data
// ("Read (0x02)").
//
// The Bus Watchdog (98, 20 ms units; "Bus Watchdog(98)"): with torque on,
// when no instruction reaches the servo within its time, the servo stops
// (Goal Position := Present Position, Profile Acceleration and Velocity :=
// 0) and the item reads -1 (0xFF); until 0 is written to it, writes of
// Goal PWM, Goal Velocity or Goal Position get a 0x04 data range error,
// and so does a write of any other value to 98 (the e-Manual names only
// 0 as clearing: the model's choice).
//
// Reboot ("Reboot (0x08)") answers first, then the servo boots for
// config.boot_time_s, deaf to the bus (so a Ping answers only after it);
// Factory Reset and a backup restore reboot the same way. The e-Manual
// gives no boot time: the default 1 s is the wait ROBOTIS's own
// DynamixelWorkbench toolbox allows after a Reboot before using the servo
// (dynamixel_driver.cpp, reboot()), not a measured figure.
//
// The physics. Each servo is the rig's joint whose servo is on a
// Dynamixel bus, found by ServoMapping::channel = the servo's id at
// start-up (an id written later keeps the servo on its joint). With
// torque on in position mode (3, or 4 multi-turn, clamped to the rig's
// servo range) the joint is driven to Goal Position - Homing Offset (less
// the turns Clear removed), and Present Position (132) is the simulated
// position rounded plus Homing Offset, Present Velocity (128) its rate
// over the last 10 ms (0.229 rpm units), Moving (122) set while that
// exceeds Moving Threshold (24) or the goal is not reached. Torque off:
// the servo is limp and holds where it stands. At power-up and after
// Reboot the goal is the present position. A stalled joint (set_stalled)
// stops moving; if it is kept commanded more than kStallErrorCounts away
// for overload_delay_s, Hardware Error Status gets the overload bit, and a
// shutdown (bits in item 63, factory 0x34 including overload) turns the
// torque off; Reboot clears the error but not the jam. Profile Velocity
// and Acceleration are kept but the motion is the SimServoBus's (its
// rated speed and lag): no profile is generated. Modes 1 and 16 (velocity,
// PWM) hold position.
//
// The line's baud is the servos' Baud Rate (8) when they agree; a servo
// whose Baud Rate differs from the line's hears nothing (its bytes are
// garbage to it), and the line follows a new rate once every servo has it
// (as a host changes all servos, then its own port).
//
// Fast Sync Read (0x8A) and Fast Bulk Read (0x9A) ("Fast Sync Read",
// firmware 45 and later): one status packet with the broadcast id built by
// the listed servos in turn, each adding its error, id, data and the CRC of
// the packet so far (the last one's is the packet's), no byte stuffing; the parts follow each other
// with no gap (the e-Manual gives none), a listed servo that does not answer leaves the packet
// short, and a servo whose read fails sends its error with zeros for its data (the model's
// choices).
//
// Not modelled (sim/README.md lists them): Protocol 1.0, drive mode bits,
// the secondary id, velocity and PWM control, profiles, the per-mode gain
// defaults.
//
// Threading: as WireDevice. create() is setup-time; the rest allocates and
// is not for a control tick.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "swingspin/core/result.hpp"
#include "swingspin/sim/sim_servo_bus.hpp"
#include "swingspin/sim/wire/faults.hpp"
#include "swingspin/sim/wire/wire_device.hpp"

namespace swingspin::sim::wire {

namespace dxl_framing {
class PacketParser;
struct Packet;
}  // namespace dxl_framing

/// Status packet error byte (e-Manual Protocol 2.0, "Error").
namespace dynamixel_error {
inline constexpr std::uint8_t kResultFail = 0x01;
inline constexpr std::uint8_t kInstruction = 0x02;
inline constexpr std::uint8_t kCrc = 0x03;
inline constexpr std::uint8_t kDataRange = 0x04;
inline constexpr std::uint8_t kDataLength = 0x05;
inline constexpr std::uint8_t kDataLimit = 0x06;
inline constexpr std::uint8_t kAccess = 0x07;
inline constexpr std::uint8_t kAlert = 0x80;
}  // namespace dynamixel_error

/// Hardware Error Status (70) bits (X-series control table).
namespace dynamixel_hardware_error {
inline constexpr std::uint8_t kInputVoltage = 1U << 0U;
inline constexpr std::uint8_t kOverheating = 1U << 2U;
inline constexpr std::uint8_t kEncoder = 1U << 3U;
inline constexpr std::uint8_t kElectricalShock = 1U << 4U;
inline constexpr std::uint8_t kOverload = 1U << 5U;
}  // namespace dynamixel_hardware_error

/// XL430-W250 control table addresses used here and in tests.
namespace dynamixel_address {
inline constexpr std::uint16_t kModelNumber = 0;
inline constexpr std::uint16_t kFirmwareVersion = 6;
inline constexpr std::uint16_t kId = 7;
inline constexpr std::uint16_t kBaudRate = 8;
inline constexpr std::uint16_t kReturnDelayTime = 9;
inline constexpr std::uint16_t kOperatingMode = 11;
inline constexpr std::uint16_t kHomingOffset = 20;
inline constexpr std::uint16_t kMovingThreshold = 24;
inline constexpr std::uint16_t kPwmLimit = 36;
inline constexpr std::uint16_t kVelocityLimit = 44;
inline constexpr std::uint16_t kMaxPositionLimit = 48;
inline constexpr std::uint16_t kMinPositionLimit = 52;
inline constexpr std::uint16_t kStartupConfiguration = 60;
inline constexpr std::uint16_t kShutdown = 63;
inline constexpr std::uint16_t kTorqueEnable = 64;
inline constexpr std::uint16_t kLed = 65;
inline constexpr std::uint16_t kStatusReturnLevel = 68;
inline constexpr std::uint16_t kRegisteredInstruction = 69;
inline constexpr std::uint16_t kHardwareErrorStatus = 70;
inline constexpr std::uint16_t kVelocityIGain = 76;
inline constexpr std::uint16_t kBusWatchdog = 98;
inline constexpr std::uint16_t kGoalPwm = 100;
inline constexpr std::uint16_t kGoalVelocity = 104;
inline constexpr std::uint16_t kProfileAcceleration = 108;
inline constexpr std::uint16_t kProfileVelocity = 112;
inline constexpr std::uint16_t kGoalPosition = 116;
inline constexpr std::uint16_t kRealtimeTick = 120;
inline constexpr std::uint16_t kMoving = 122;
inline constexpr std::uint16_t kMovingStatus = 123;
inline constexpr std::uint16_t kPresentVelocity = 128;
inline constexpr std::uint16_t kPresentPosition = 132;
inline constexpr std::uint16_t kVelocityTrajectory = 136;
inline constexpr std::uint16_t kPositionTrajectory = 140;
inline constexpr std::uint16_t kPresentInputVoltage = 144;
inline constexpr std::uint16_t kPresentTemperature = 146;
inline constexpr std::uint16_t kBackupReady = 147;
/// Indirect Address 1..28 (2 bytes each) and Indirect Data 1..28.
inline constexpr std::uint16_t kIndirectAddress1 = 168;
inline constexpr std::uint16_t kIndirectData1 = 224;
/// Indirect Address 29..56 and Indirect Data 29..56.
inline constexpr std::uint16_t kIndirectAddress29 = 578;
inline constexpr std::uint16_t kIndirectData29 = 634;
/// One past the last address of the table (Indirect Data 56 is 661).
inline constexpr std::uint16_t kTableSize = 662;
}  // namespace dynamixel_address

/// CRC-16 of Protocol 2.0 (polynomial 0x8005, initial 0, MSB first, no
/// final XOR: CRC-16/BUYPASS; "123456789" -> 0xFEE8).
std::uint16_t dynamixel_crc16(std::span<const std::uint8_t> bytes) noexcept;

/// The baud rate of a Baud Rate (8) value: 0 9600, 1 57600, 2 115200,
/// 3 1M, 4 2M, 5 3M, 6 4M, 7 4.5M; nullopt for others.
std::optional<int> dynamixel_baud(std::uint8_t index) noexcept;

/// Byte stuffing: FF FF FD -> FF FF FD FD (unstuff undoes it).
std::vector<std::uint8_t> dynamixel_stuff(std::span<const std::uint8_t> bytes);
std::vector<std::uint8_t> dynamixel_unstuff(std::span<const std::uint8_t> bytes);

struct DynamixelDeviceConfig {
  /// Baud Rate (8) of every servo at start-up (factory 1: 57600).
  std::uint8_t baud_index = 1;
  /// Return Delay Time (9) at start-up, 2 us units (factory 250: 500 us).
  std::uint8_t return_delay = 250;
  std::uint16_t model_number = 1060;  ///< XL430-W250
  /// Firmware Version (6); the firmware-dependent rules above follow it.
  std::uint8_t firmware_version = 46;
  /// Time the servo takes on top of its return delay (assumed 0).
  double processing_delay_s = 0.0;
  /// A stalled servo kept commanded away flags overload after this long
  /// (an assumed figure; the e-Manual gives none).
  double overload_delay_s = 0.1;
  /// An unfinished packet is dropped after this long without a byte (at
  /// least 20 byte times at the line's baud).
  double packet_timeout_s = 0.005;
  /// How long a servo is deaf after Reboot, Factory Reset or a backup
  /// restore, [0, 10] s (see above: not a manual figure).
  double boot_time_s = 1.0;
};

/// Distance (counts) from its goal beyond which a stalled, driven servo
/// counts as straining (and will flag overload).
inline constexpr double kStallErrorCounts = 16.0;

class DynamixelDevice final : public WireDevice {
 public:
  /// One servo per rig joint on a Dynamixel bus, id = ServoMapping::channel
  /// (0..252, distinct); Min/Max Position Limit from the joint's servo
  /// range (rounded inward, within 0..4095). Errors (out_of_range) name the
  /// joint or field: no Dynamixel joint, an id out of range or repeated, a
  /// baud index without a rate, a negative or non-finite delay.
  static Result<std::unique_ptr<DynamixelDevice>> create(SimServoBus& bus,
                                                         const DynamixelDeviceConfig& config = {});

  DynamixelDevice(const DynamixelDevice&) = delete;
  DynamixelDevice& operator=(const DynamixelDevice&) = delete;
  DynamixelDevice(DynamixelDevice&&) = delete;
  DynamixelDevice& operator=(DynamixelDevice&&) = delete;
  ~DynamixelDevice() override;

  void receive(std::uint8_t byte, double t_s, ReplySink& out) override;
  void tick(double t_s, ReplySink& out) override;
  [[nodiscard]] int baud() const noexcept override;
  [[nodiscard]] std::string_view name() const noexcept override { return "dynamixel"; }

  // --- the simulation's side (inside WireServer::with_rig) ---------------
  [[nodiscard]] const CommandLog& log() const noexcept { return log_; }
  [[nodiscard]] CommandLog& log() noexcept { return log_; }
  /// Rig joints this bus drives (0..2), in id order at start-up.
  [[nodiscard]] std::vector<std::size_t> joints() const;
  /// A control table item of the servo on `joint` as a Read would give it
  /// (little-endian, `size` 1, 2 or 4 bytes, unsigned; Indirect Data
  /// through its address), without refreshing the present values; nullopt
  /// for a joint not on this bus or an address beyond the table.
  [[nodiscard]] std::optional<std::uint32_t> item(std::size_t joint, std::uint16_t address,
                                                  std::size_t size) const noexcept;
  /// True while the servo on `joint` is rebooting (deaf to the bus).
  [[nodiscard]] bool booting(std::size_t joint) const noexcept;
  /// Stalls or frees the servo on `joint`. False for a joint not on this bus.
  bool set_stalled(std::size_t joint, bool stalled) noexcept;
  /// Raises Hardware Error Status bits on `joint`'s servo (as the servo
  /// detecting overheating or low voltage would), with its shutdown.
  bool inject_hardware_error(std::size_t joint, std::uint8_t bits) noexcept;
  [[nodiscard]] const DynamixelDeviceConfig& config() const noexcept { return config_; }

 private:
  using Table = std::array<std::uint8_t, dynamixel_address::kTableSize>;
  struct Servo {
    std::size_t joint = 0;
    Table table{};
    std::optional<std::pair<std::uint16_t, std::vector<std::uint8_t>>> registered;
    std::optional<double> straining_since_s;
    std::optional<double> booting_until_s;  ///< deaf until then (Reboot)
    std::optional<Table> backup;            ///< Control Table Backup
    std::int64_t cleared_counts = 0;        ///< whole turns Clear took off
    double last_instruction_s = 0.0;
  };
  struct Reply {
    const Servo* servo;
    std::vector<std::uint8_t> bytes;
  };
  /// One byte a write changes (Indirect Data resolved to its target).
  struct ByteWrite {
    std::uint16_t address;
    std::uint8_t value;
  };
  struct Exchange;  // one instruction being answered (dynamixel_instructions.cpp)

  DynamixelDevice(SimServoBus& bus, const DynamixelDeviceConfig& config);

  // Framing and dispatch (dynamixel_device.cpp, dynamixel_instructions.cpp).
  void parse(double t_s, ReplySink& out);
  void handle(const dxl_framing::Packet& packet, double t_s, ReplySink& out);
  void send_replies(const std::vector<Reply>& replies, ReplySink& out);

  // One function per instruction (dynamixel_instructions.cpp).
  void on_ping(Exchange& x);
  void on_read(Exchange& x);
  void on_write(Exchange& x, bool registered);
  void on_action(Exchange& x);
  void on_factory_reset(Exchange& x);
  void on_reboot(Exchange& x);
  void on_clear(Exchange& x);
  void on_backup(Exchange& x);
  void on_sync_read(Exchange& x);
  void on_bulk_read(Exchange& x);
  void on_sync_write(Exchange& x);
  void on_bulk_write(Exchange& x);
  void on_fast_read(Exchange& x);
  void answer(Exchange& x, Servo* s, std::uint8_t error, std::span<const std::uint8_t> data,
              std::uint8_t min_level);

  // The servos (dynamixel_device.cpp).
  [[nodiscard]] Servo* find(std::uint8_t id) noexcept;
  [[nodiscard]] std::vector<Servo*> hearing() noexcept;
  [[nodiscard]] std::uint8_t status_error(const Servo& s, std::uint8_t error) const noexcept;
  [[nodiscard]] std::vector<std::uint8_t> status(const Servo& s, std::uint8_t error,
                                                 std::span<const std::uint8_t> params) const;
  [[nodiscard]] std::uint8_t byte_at(const Servo& s, std::uint16_t address) const noexcept;
  [[nodiscard]] std::uint8_t resolve_write(const Servo& s, std::uint16_t address,
                                           std::span<const std::uint8_t> data,
                                           std::vector<ByteWrite>& out) const;
  [[nodiscard]] std::uint8_t check_write(const Servo& s,
                                         std::span<const ByteWrite> bytes) const noexcept;
  [[nodiscard]] std::uint8_t write(Servo& s, std::uint16_t address,
                                   std::span<const std::uint8_t> data, bool apply);
  void apply_write(Servo& s, std::span<const ByteWrite> bytes) noexcept;
  [[nodiscard]] std::uint8_t read(Servo& s, std::uint16_t address, std::uint16_t length,
                                  std::vector<std::uint8_t>& data) noexcept;
  void refresh(Servo& s) noexcept;
  void hold_where_it_stands(Servo& s) noexcept;
  void begin_boot(Servo& s, double t_s) noexcept;
  void finish_boot(Servo& s) noexcept;
  void factory_reset(Servo& s, std::uint8_t mode) noexcept;
  void update_drive(Servo& s) noexcept;
  void latch_hardware_error(Servo& s, std::uint8_t bits) noexcept;
  void follow_line_baud() noexcept;
  void advance(double t_s) noexcept;
  [[nodiscard]] double reply_delay_s(const Servo& s) const noexcept;
  [[nodiscard]] double byte_time_s() const noexcept;

  DynamixelDeviceConfig config_;
  JointDrive drive_;
  std::vector<Servo> servos_;  ///< by id at start-up
  std::uint8_t line_baud_index_;
  CommandLog log_;
  std::unique_ptr<dxl_framing::PacketParser> parser_;
  double last_byte_s_ = 0.0;
  double now_s_ = 0.0;
};

}  // namespace swingspin::sim::wire
