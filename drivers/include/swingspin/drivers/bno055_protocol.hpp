// Bosch BNO055 absolute orientation sensor: its UART protocol and data
// formats, as pure functions over byte spans (requests, replies, status
// codes, quaternion / CALIB_STAT / SYS_STATUS decoding, axis remap, the
// calibration profile and its text file). No I/O; noexcept and
// allocation-free unless they return a Result or a string. The sensor on a
// serial port is Bno055Sensor (bno055.hpp).
//
// Source: Bosch Sensortec, "BNO055 Intelligent 9-axis absolute orientation
// sensor", datasheet BST-BNO055-DS000 (rev. 1.4 / 14): section 3.3
// (operation modes, Table 3-6 switching times), 3.4 (axis remap, placements
// P0..P7), 3.6.1 (UNIT_SEL), 3.6.4 (calibration profile), 3.6.5.5
// (quaternion output data), 4.2-4.3 (register map, page 0), 4.7 (UART
// protocol: read/write requests, response and status bytes).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"

namespace swingspin::drivers::bno055 {

// Register map, page 0 (section 4.2, Table 4-2) ----------------------------
namespace reg {
inline constexpr std::uint8_t chip_id = 0x00;
inline constexpr std::uint8_t page_id = 0x07;  ///< on both pages
inline constexpr std::uint8_t eul = 0x1A;      ///< heading, roll, pitch: 6 bytes
inline constexpr std::uint8_t qua = 0x20;      ///< w, x, y, z: 8 bytes
inline constexpr std::uint8_t calib_stat = 0x35;
inline constexpr std::uint8_t st_result = 0x36;
inline constexpr std::uint8_t sys_status = 0x39;
inline constexpr std::uint8_t sys_err = 0x3A;
inline constexpr std::uint8_t unit_sel = 0x3B;
inline constexpr std::uint8_t opr_mode = 0x3D;
inline constexpr std::uint8_t pwr_mode = 0x3E;
inline constexpr std::uint8_t sys_trigger = 0x3F;
inline constexpr std::uint8_t axis_map_config = 0x41;
inline constexpr std::uint8_t axis_map_sign = 0x42;
inline constexpr std::uint8_t calibration_profile = 0x55;  ///< 0x55..0x6A
}  // namespace reg

inline constexpr std::uint8_t kChipId = 0xA0;
/// A byte as messages show it: "0xA0".
std::string hex_byte(std::uint8_t value);
/// SYS_TRIGGER bit 5 (RST_SYS): reset the chip.
inline constexpr std::uint8_t kSysTriggerReset = 0x20;
/// Power-on reset to normal mode (section 1, Table 0-2: "POR time" 650 ms).
inline constexpr double kResetTime_s = 0.650;
inline constexpr std::size_t kProfileBytes = 22;
/// Longest register transfer over UART (section 4.7: length 1..128).
inline constexpr std::size_t kMaxTransfer = 128;
/// Fusion output data rate in IMU and NDOF (section 3.3, Table 3-5).
inline constexpr double kFusionRate_hz = 100.0;
/// 1 quaternion = 2^14 LSB (section 3.6.5.5, Table 3-31).
inline constexpr double kQuaternionLsb = 16384.0;

// Operation modes (section 3.3, Table 3-5; register OPR_MODE) ---------------
enum class OperatingMode : std::uint8_t {
  config = 0x00,
  acc_only = 0x01,
  mag_only = 0x02,
  gyro_only = 0x03,
  acc_mag = 0x04,
  acc_gyro = 0x05,
  mag_gyro = 0x06,
  amg = 0x07,
  imu = 0x08,
  compass = 0x09,
  m4g = 0x0A,
  ndof_fmc_off = 0x0B,
  ndof = 0x0C,
};
std::string_view to_string(OperatingMode mode) noexcept;
/// Time to wait after writing OPR_MODE (Table 3-6): 7 ms from CONFIG to any
/// operation mode, 19 ms from any operation mode to CONFIG (0 for no change).
double mode_switch_delay_s(OperatingMode from, OperatingMode to) noexcept;

// UART protocol (section 4.7) ------------------------------------------------
inline constexpr std::uint8_t kStartByte = 0xAA;
inline constexpr std::uint8_t kWriteCommand = 0x00;
inline constexpr std::uint8_t kReadCommand = 0x01;
inline constexpr std::uint8_t kReadReply = 0xBB;    ///< BB length data...
inline constexpr std::uint8_t kStatusReply = 0xEE;  ///< EE status

/// The status byte of an `EE` reply (section 4.7.2, Table 4-8).
enum class UartStatus : std::uint8_t {
  write_success = 0x01,
  read_fail = 0x02,
  write_fail = 0x03,
  invalid_address = 0x04,  ///< REGMAP_INVALID_ADDRESS
  write_disabled = 0x05,   ///< REGMAP_WRITE_DISABLED (read-only register)
  wrong_start_byte = 0x06,
  bus_over_run = 0x07,  ///< the chip was busy (fusion): retry
  max_length = 0x08,
  min_length = 0x09,
  receive_character_timeout = 0x0A,  ///< a request stalled mid-packet
};
/// The datasheet's name in lower case ("bus_over_run"); "unknown" otherwise.
std::string_view to_string(UartStatus status) noexcept;
/// Statuses worth repeating the request for: bus over-run, and the ones
/// that mean the request was garbled on the line (wrong start byte, receive
/// character timeout). The others answer the request itself.
bool is_transient(UartStatus status) noexcept;

using ReadRequest = std::array<std::uint8_t, 4>;
/// `AA 01 reg length`. Precondition: 1 <= length <= 128.
ReadRequest encode_read(std::uint8_t reg, std::size_t length) noexcept;

/// `AA 00 reg length data...`, in a fixed buffer (no allocation).
struct WriteRequest {
  std::array<std::uint8_t, 4 + kMaxTransfer> bytes{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::uint8_t> span() const noexcept { return {bytes.data(), size}; }
};
/// Precondition: 1 <= data.size() <= 128.
WriteRequest encode_write(std::uint8_t reg, std::span<const std::uint8_t> data) noexcept;

/// What the first two bytes of a reply announce.
struct ReplyHeader {
  enum class Kind : std::uint8_t {
    data,       ///< `BB length`: `length` data bytes follow
    status,     ///< `EE status`: the reply is complete
    malformed,  ///< neither: a first byte other than BB/EE, BB 00, or an unknown status
  };
  Kind kind = Kind::malformed;
  std::size_t length = 0;  ///< data: bytes that follow
  UartStatus status = UartStatus::read_fail;
};
ReplyHeader decode_reply_header(std::uint8_t first, std::uint8_t second) noexcept;

/// A whole reply to a read of `requested` bytes, checked.
struct ReadReply {
  enum class Kind : std::uint8_t {
    data,        ///< `data` holds the requested bytes
    status,      ///< the chip answered `EE status` instead
    malformed,   ///< a header that is neither, or a length other than requested
    incomplete,  ///< fewer bytes than the header announces
  };
  Kind kind = Kind::malformed;
  UartStatus status = UartStatus::read_fail;
  std::span<const std::uint8_t> data;
};
ReadReply decode_read_reply(std::span<const std::uint8_t> reply, std::size_t requested) noexcept;

// Output data (sections 3.6.5.5, 4.3.54-4.3.59) ------------------------------

/// QUA_DATA as the chip sends it: w, x, y, z, signed 16-bit little-endian.
struct RawQuaternion {
  std::int16_t w = 0;
  std::int16_t x = 0;
  std::int16_t y = 0;
  std::int16_t z = 0;
};
RawQuaternion decode_quaternion(std::span<const std::uint8_t, 8> bytes) noexcept;
/// w, x, y, z in units of 1 (raw / 2^14), not normalised.
std::array<double, 4> quaternion_wxyz(const RawQuaternion& raw) noexcept;
/// How far the norm of a decoded quaternion may be from 1 for a sample to
/// count as good. Rounding to 2^-14 moves the norm by at most 1.3e-4; the
/// chip writes all zeros while it has no fusion output, and garbage on the
/// line gives norms anywhere.
inline constexpr double kQuaternionNormTolerance = 0.02;
/// The rotation of a good sample (normalised), nullopt for a zero or
/// garbage quaternion (norm outside 1 +- kQuaternionNormTolerance).
std::optional<Rotation> quaternion_rotation(const RawQuaternion& raw) noexcept;

/// CALIB_STAT (0x35, section 4.3.54): 0 = not calibrated .. 3 = fully.
struct CalibrationStatus {
  std::uint8_t sys = 0;
  std::uint8_t gyr = 0;
  std::uint8_t acc = 0;
  std::uint8_t mag = 0;
  friend bool operator==(const CalibrationStatus&, const CalibrationStatus&) = default;
};
/// Bits 7:6 sys, 5:4 gyr, 3:2 acc, 1:0 mag.
CalibrationStatus decode_calib_stat(std::uint8_t value) noexcept;

/// SYS_STATUS (0x39, section 4.3.58).
enum class SystemStatus : std::uint8_t {
  idle = 0,
  system_error = 1,
  initializing_peripherals = 2,
  system_initialization = 3,
  executing_selftest = 4,
  fusion_running = 5,
  running_without_fusion = 6,
};
std::string_view to_string(SystemStatus status) noexcept;
/// nullopt for values above 6.
std::optional<SystemStatus> decode_sys_status(std::uint8_t value) noexcept;
/// SYS_ERR (0x3A, section 4.3.59), meaningful when SYS_STATUS is
/// system_error: e.g. 0x0A -> "sensor configuration error".
std::string_view describe_sys_err(std::uint8_t value) noexcept;

/// UNIT_SEL (0x3B, section 3.6.1, Table 3-11). The quaternion has no unit;
/// this picks the units of the other outputs.
struct UnitSelection {
  bool accel_mg = false;             ///< bit 0: mg instead of m/s^2
  bool gyro_rad_s = true;            ///< bit 1: rad/s instead of deg/s
  bool euler_rad = true;             ///< bit 2: radians instead of degrees
  bool temperature_f = false;        ///< bit 4: Fahrenheit instead of Celsius
  bool android_orientation = false;  ///< bit 7: Android pitch convention instead of Windows
};
std::uint8_t encode_unit_sel(const UnitSelection& units) noexcept;

// Axis remap (section 3.4, Tables 3-7 and 3-8) --------------------------------

enum class Axis : std::uint8_t { x = 0, y = 1, z = 2 };
struct SignedAxis {
  Axis axis = Axis::x;
  bool negative = false;
  friend bool operator==(const SignedAxis&, const SignedAxis&) = default;
};
/// Which of the chip's own axes (and with which sign) becomes the remapped
/// X, Y and Z axes the chip reports in: `x = {Axis::y, true}` makes the
/// reported X axis the chip's -Y. The identity is placement P1, the reset
/// default.
struct AxisRemap {
  SignedAxis x{Axis::x, false};
  SignedAxis y{Axis::y, false};
  SignedAxis z{Axis::z, false};
  friend bool operator==(const AxisRemap&, const AxisRemap&) = default;
};
/// AXIS_MAP_CONFIG (0x41: bits 1:0 X, 3:2 Y, 5:4 Z, value 0 = x, 1 = y,
/// 2 = z) and AXIS_MAP_SIGN (0x42: bit 2 X, 1 Y, 0 Z, 1 = negative).
struct AxisRemapRegisters {
  std::uint8_t config = 0x24;
  std::uint8_t sign = 0x00;
  friend bool operator==(const AxisRemapRegisters&, const AxisRemapRegisters&) = default;
};
/// out_of_range when two remapped axes take the same chip axis (the chip
/// silently ignores such a write, section 3.4), reflection when the signs
/// make a left-handed frame (fusion output of a mirrored frame is no
/// rotation).
Result<AxisRemapRegisters> encode_axis_remap(const AxisRemap& remap);
/// out_of_range for a field value of 3 or a repeated axis (bits 7:6 of the
/// config and 7:3 of the sign are ignored, as reserved).
Result<AxisRemap> decode_axis_remap(const AxisRemapRegisters& registers);
/// The rotation from remapped coordinates to the chip's own:
/// q_chip_remapped (columns: the remapped axes in chip coordinates).
/// Precondition: a proper remap (encode_axis_remap accepts it).
Rotation remap_rotation(const AxisRemap& remap) noexcept;

/// The eight mounting placements of section 3.4 (Figure 3-1 / Table 3-8).
enum class Placement : std::uint8_t { p0, p1, p2, p3, p4, p5, p6, p7 };
AxisRemapRegisters placement_registers(Placement placement) noexcept;
/// The remap of a placement (every placement is a proper rotation).
AxisRemap placement_remap(Placement placement) noexcept;
/// "P0".."P7", or three signed axes "x,-z,y" (the chip axes that become the
/// remapped X, Y, Z; spaces ignored, case-insensitive, '+' optional).
/// Errors name what is wrong (parse, out_of_range, reflection).
Result<AxisRemap> parse_axis_remap(std::string_view text);
/// "x,-z,y" form.
std::string format_axis_remap(const AxisRemap& remap);

// Calibration profile (section 3.6.4, registers 0x55..0x6A) -------------------

struct CalibrationProfile {
  std::array<std::int16_t, 3> acc_offset{};  ///< ACC_OFFSET_X/Y/Z (0x55..0x5A)
  std::array<std::int16_t, 3> mag_offset{};  ///< MAG_OFFSET_X/Y/Z (0x5B..0x60)
  std::array<std::int16_t, 3> gyr_offset{};  ///< GYR_OFFSET_X/Y/Z (0x61..0x66)
  std::int16_t acc_radius = 0;               ///< ACC_RADIUS (0x67..0x68)
  std::int16_t mag_radius = 0;               ///< MAG_RADIUS (0x69..0x6A)
  friend bool operator==(const CalibrationProfile&, const CalibrationProfile&) = default;
};
/// The 22 register bytes, each value little-endian, in register order.
std::array<std::uint8_t, kProfileBytes> encode_profile(const CalibrationProfile& profile) noexcept;
CalibrationProfile decode_profile(std::span<const std::uint8_t, kProfileBytes> bytes) noexcept;

/// The text file of a profile (swingspin's format 1):
///   # comment lines (a header naming the datasheet section, CALIB_STAT at save)
///   format bno055-calibration-1
///   acc_offset X Y Z        (raw register values, signed 16-bit)
///   mag_offset X Y Z
///   gyr_offset X Y Z
///   acc_radius R
///   mag_radius R
/// Keys may come in any order after the format line, each exactly once.
std::string format_calibration_file(const CalibrationProfile& profile,
                                    const std::optional<CalibrationStatus>& status_at_save);
/// parse errors say "<name> line N: what" (or what is missing).
Result<CalibrationProfile> parse_calibration_file(std::string_view text, std::string_view name);
/// Reads and parses a file (io error when it cannot be read).
Result<CalibrationProfile> load_calibration_file(const std::filesystem::path& path);
/// Writes the file through a temporary and a rename (io error naming the path).
Status save_calibration_file(const std::filesystem::path& path, const CalibrationProfile& profile,
                             const std::optional<CalibrationStatus>& status_at_save);

}  // namespace swingspin::drivers::bno055
