// A simulated Bosch BNO055 on its UART, byte for byte as datasheet
// BST-BNO055-DS000 (rev. 1.4) defines it: section 4.7 (UART protocol and
// its status replies), 4.2-4.3 (register map, pages 0 and 1), 3.3 (operation
// modes, Table 3-6 switching times: CONFIG -> other 7 ms, other -> CONFIG
// 19 ms), 3.4 (axis remap), 3.6.1 (UNIT_SEL), 3.6.4 (calibration profile),
// 3.6.5.5 (quaternion, 1 = 2^14 LSB), 4.3.54/58/59 (CALIB_STAT, SYS_STATUS,
// SYS_ERR). It is written from the datasheet independently of the driver
// (drivers/bno055.hpp), so the two check each other.
//
// What it does:
//  - Requests `AA 00 reg len data` (write) and `AA 01 reg len` (read); replies
//    `EE 01` (write success), `BB len data`, or `EE status`: 04 invalid address
//    (a range past 0x7F, or one that touches a reserved register: the
//    datasheet is silent on reserved registers, so the simulation takes one
//    rule for reads and writes, single and spanning alike: any reserved
//    register in the range refuses the whole request; stricter than a chip
//    can be, so a driver that passes never depends on what one holds), 05
//    write disabled (a read-only register), 03 write fail (a configuration
//    register written outside CONFIG mode, an OPR_MODE value above 0x0C, a
//    PAGE_ID above 1; the datasheet names no status for these: this is the
//    simulation's choice), 06 wrong start byte (first byte not AA, or a
//    command byte other than 00/01), 08 max length (len > 128), 09 min
//    length (len 0), 0A receive character timeout (a request stalled
//    mid-packet for longer than char_timeout_s: 10 ms by default, an
//    assumption, the datasheet gives no figure), 07 bus over-run (injected,
//    and for any request while a mode switch is in progress: the chip is
//    busy). After a 06 or 08 the rest of the garbled burst is discarded
//    until the line has been quiet for char_timeout_s (one error reply per
//    burst, not one per byte).
//  - Writes are atomic: a request with any bad register changes nothing.
//    An AXIS_MAP_CONFIG that assigns one axis twice is ignored with EE 01, as
//    section 3.4 says the chip does.
//  - Register map with the reset values of Table 4-2 (CHIP_ID A0, ACC_ID FB,
//    MAG_ID 32, GYR_ID 0F, SW_REV 0x0311, BL_REV 0x15, UNIT_SEL 0x80,
//    AXIS_MAP_CONFIG 0x24, SIGN 0x00, ST_RESULT 0x0F), page 1 with its
//    configuration registers and a UNIQUE_ID derived from the seed.
//  - OPR_MODE: all writable registers are writable in CONFIG mode; in an
//    operation mode only OPR_MODE, PAGE_ID, SYS_TRIGGER and page 1's INT_MSK/
//    INT_EN (section 3.3.1). In CONFIG mode the output registers read zero
//    and SYS_STATUS is 0 (idle); in a fusion mode (IMU, COMPASS, M4G,
//    NDOF_FMC_OFF, NDOF) SYS_STATUS is 5 and the fusion output is updated at
//    100 Hz from the SimImu; non-fusion modes report 6 and zero fusion data.
//  - The earth frame (section 3.6.5, Table 3-13; 3.4's default placement
//    has heading 0 with the chip's +Y to magnetic north): the fused
//    orientation is relative to the earth, X east, Y magnetic north, Z up
//    against gravity. The SimImu reports in the simulator's world (Y up,
//    the thorax's frame by default); the device turns it into the earth
//    frame with world +X at heading world_x_heading_deg (clockwise from
//    north; default 90, east: where swingspin's uncalibrated readout puts a
//    Z-up sensor's thorax forward, as it would for a real subject facing
//    east; a subject facing elsewhere needs the heading calibration, as on
//    hardware). So the arm hanging with the chip's +Y up the humerus reads
//    pitch or roll about 90 deg, as a real chip does, not a chip lying flat.
//  - Fusion output: q = q_earth_world * q_world_imu (the SimImu's newest
//    sample: the rig's mounting and the SimImu's own errors) * N *
//    q_chip_remapped, N a rotation vector of three gaussian components of
//    sqrt(rest_jitter^2 + noise^2) deg rms, quantised to 2^-14 (QUA
//    0x20..0x27, 3.6.5.5). EUL (0x1A..0x1F, 3.6.5.4) per Table 3-13: heading
//    increasing clockwise seen from above, in [0, 360) deg (a value that
//    rounds to 360 reads 0), roll +-90 and pitch +-180, pitch's sense
//    following UNIT_SEL bit 7 (Android, the reset value, or Windows); the
//    table gives ranges and senses, not the sequence: taken as q = Rz(-heading)
//    Ry(roll) Rx(pitch) (the simulation's reading). 1/16 deg or 1/900 rad per
//    UNIT_SEL bit 2.
//  - The raw and derived data (3.6.5.1-3.6.5.7), updated with the fusion
//    output at 100 Hz in every operation mode, in the remapped axes and the
//    units UNIT_SEL picks (Table 3-11: acceleration 1 m/s^2 = 100 LSB or
//    1 mg = 1 LSB, field 1 uT = 16 LSB, rate 1 dps = 16 LSB or 1 rps = 900
//    LSB): ACC, MAG and GYR of the sensors the mode runs (Table 3-5; zero
//    for the others), LIA and GRV in fusion modes only. They agree with the
//    reported orientation q: GRV = q^-1 (0, 0, 9.80665), LIA = q^-1 times
//    the sensor's true linear acceleration (SimImu::motion_at), ACC = LIA +
//    GRV, MAG = q^-1 of a field of mag_field_uT to the north inclined
//    mag_inclination_deg below the horizontal (assumed figures), GYR the
//    true angular rate. TEMP reads 23 deg C, 1 LSB = 1 deg C or 2 deg F
//    (Table 3-37: 37 with UNIT_SEL bit 4).
//  - CALIB_STAT: each sensor in use rises 0 -> 3 over its calibration time
//    while a fusion mode runs (level n after n/3 of it; mag only in modes that
//    use it; sys = the lowest of those in use), all within
//    restored_calibrated_after_s once a profile has been written. The profile
//    registers (0x55..0x6A) hold what was written, and `learned_profile` once
//    the chip has calibrated itself (sys 3 without a restored profile).
//  - SYS_TRIGGER bit 5 (RST_SYS): EE 01, then the chip boots for 650 ms
//    (ignoring every byte) and comes back with the reset values.
//  - Faults: frozen output (the quaternion stops updating; the chip still
//    answers), added noise, bus over-run at a rate or every Nth read.
//
// Threading: as WireDevice (one thread, the wire server's). Lifetimes: the
// SimImu must outlive the device. Timing: the device reads the SimImu when
// its output updates, so the SimImu's clock must be at the t_s the device is
// given (the wire server advances both together).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/core/rotation.hpp"
#include "swingspin/sim/sim_imu.hpp"
#include "swingspin/sim/wire/wire_device.hpp"

namespace swingspin::sim::wire {

struct Bno055DeviceFaults {
  bool frozen = false;         ///< fusion output stops updating
  double noise_deg_rms = 0.0;  ///< added per-axis noise, [0, 45]
  double overrun_rate = 0.0;   ///< probability that a read is answered EE 07, [0, 1]
  /// Every Nth read (N >= 1, counted from the first) is answered EE 07.
  std::optional<std::uint32_t> overrun_every_nth_read;
};

struct Bno055DeviceConfig {
  Bno055DeviceFaults faults;
  /// The fused output's own flicker at rest, [0, 45] deg rms per axis: a
  /// real chip's quaternion moves in its last bits even when still (an
  /// assumed figure, about 3 LSB); 0 makes a still sensor repeat bit-identical
  /// values, which a driver's frozen-output check flags.
  double rest_jitter_deg_rms = 0.02;
  /// A request that stalls this long mid-packet gets EE 0A, (0, 1] s.
  double char_timeout_s = 0.010;
  /// Processing time before a reply starts, [0, 0.1] s (an assumption).
  double reply_delay_s = 0.0002;
  /// Fusion time until each sensor is fully calibrated (3), (0, 3600] s
  /// (assumed: the datasheet gives procedures, not times).
  double gyr_calibrated_after_s = 1.0;
  double acc_calibrated_after_s = 3.0;
  double mag_calibrated_after_s = 5.0;
  /// The same once a calibration profile has been written, (0, 3600] s.
  double restored_calibrated_after_s = 0.2;
  /// The profile registers' content once the chip has calibrated itself.
  std::array<std::uint8_t, 22> learned_profile{0xF6, 0xFF, 0x1C, 0x00, 0xE2, 0xFF,  // acc
                                               0x4B, 0x01, 0x9C, 0xFF, 0x30, 0x02,  // mag
                                               0xFE, 0xFF, 0x01, 0x00, 0x00, 0x00,  // gyr
                                               0xE8, 0x03, 0x2C, 0x03};             // radii
  /// Where the simulator's world +X points, clockwise from magnetic north
  /// seen from above, [0, 360] deg (see above; 90: east).
  double world_x_heading_deg = 90.0;
  /// The earth's field (assumed figures, mid-latitude): (0, 1000] uT, and
  /// its inclination below the horizontal, [-90, 90] deg.
  double mag_field_uT = 50.0;
  double mag_inclination_deg = 60.0;
  std::uint64_t seed = 1;  ///< noise and over-run draws (std::mt19937_64)
};

class Bno055Device final : public WireDevice {
 public:
  /// Traffic seen and answered.
  struct Counters {
    std::uint64_t requests = 0;  ///< complete requests (read or write)
    std::uint64_t reads = 0;     ///< complete read requests
    std::uint64_t writes = 0;    ///< complete write requests
    std::uint64_t overruns_injected = 0;
    std::uint64_t fusion_updates = 0;  ///< output updates (any operation mode)
    /// Replies per status byte (index: the status, 0x01..0x0A).
    std::array<std::uint64_t, 11> status_replies{};
  };

  /// The config's ranges (out_of_range / non_finite, naming the field).
  static Status check(const Bno055DeviceConfig& config);
  /// Precondition: check(config) passes (values outside the ranges are
  /// clamped into them).
  Bno055Device(SimImu& imu, const Bno055DeviceConfig& config);

  void receive(std::uint8_t byte, double t_s, ReplySink& out) override;
  void tick(double t_s, ReplySink& out) override;
  [[nodiscard]] int baud() const noexcept override { return 115200; }
  [[nodiscard]] std::string_view name() const noexcept override { return "bno055"; }

  /// Fault injection (scripted by tests or the wire server), clamped into
  /// the ranges of Bno055DeviceFaults.
  void set_faults(const Bno055DeviceFaults& faults) noexcept;
  [[nodiscard]] const Bno055DeviceFaults& faults() const noexcept { return faults_; }

  // Inspection --------------------------------------------------------------
  /// A register's value now (page 0 or 1); 0 for a reserved one (which a
  /// read refuses).
  [[nodiscard]] std::uint8_t register_value(int page, std::uint8_t reg) const noexcept;
  /// The 22 profile bytes (0x55..0x6A).
  [[nodiscard]] std::array<std::uint8_t, 22> profile() const noexcept;
  /// OPR_MODE in effect (a pending switch not yet).
  [[nodiscard]] std::uint8_t operating_mode() const noexcept { return mode_; }
  [[nodiscard]] bool booting() const noexcept { return boot_done_s_.has_value(); }
  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }
  /// The output quaternion as last quantised (w, x, y, z raw).
  [[nodiscard]] std::array<std::int16_t, 4> quaternion_raw() const noexcept;

 private:
  enum class Parse : std::uint8_t { idle, command, reg, length, data, discarding };
  enum class Access : std::uint8_t { reserved, read_only, any_mode, config_only };

  void advance(double t_s);
  void apply_mode(std::uint8_t mode, double t_s);
  void update_outputs();
  void update_calibration();
  void reset_registers();
  void recompute_remap();
  [[nodiscard]] Access access(int page, std::uint8_t reg) const noexcept;
  [[nodiscard]] bool switching() const noexcept { return switch_done_s_.has_value(); }
  void reply_status(std::uint8_t status, ReplySink& out);
  void complete_read(ReplySink& out);
  void complete_write(double t_s, ReplySink& out);
  [[nodiscard]] Rotation draw_noise();

  SimImu& imu_;
  Bno055DeviceConfig config_;
  Bno055DeviceFaults faults_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};

  std::array<std::uint8_t, 128> page0_{};
  std::array<std::uint8_t, 128> page1_{};
  int page_ = 0;
  std::uint8_t mode_ = 0;  ///< OPR_MODE in effect
  std::uint8_t pending_mode_ = 0;
  std::optional<double> switch_done_s_;
  std::optional<double> boot_done_s_;
  Rotation q_chip_remapped_ = Rotation::identity();
  Rotation q_earth_world_ = Rotation::identity();
  Eigen::Vector3d mag_earth_uT_ = Eigen::Vector3d::Zero();
  std::array<std::int16_t, 4> q_raw_{};

  double now_s_ = 0.0;
  double next_fusion_s_ = 0.0;
  double fusion_time_s_ = 0.0;  ///< time spent in fusion modes (calibration)
  bool profile_restored_ = false;
  bool learned_written_ = false;

  Parse parse_ = Parse::idle;
  double last_byte_s_ = 0.0;
  bool is_write_ = false;
  std::uint8_t reg_ = 0;
  std::size_t length_ = 0;
  std::vector<std::uint8_t> data_;

  std::uint64_t reads_seen_ = 0;  ///< for overrun_every_nth_read
  Counters counters_;
};

}  // namespace swingspin::sim::wire
