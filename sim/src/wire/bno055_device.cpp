// The simulated BNO055 (datasheet BST-BNO055-DS000; sections cited in
// bno055_device.hpp and below).
#include "swingspin/sim/wire/bno055_device.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "swingspin/core/angles.hpp"

namespace swingspin::sim::wire {
namespace {

// Section 4.7.
constexpr std::uint8_t kStart = 0xAA;
constexpr std::uint8_t kWrite = 0x00;
constexpr std::uint8_t kRead = 0x01;
constexpr std::uint8_t kReadOk = 0xBB;
constexpr std::uint8_t kStatus = 0xEE;
constexpr std::uint8_t kWriteSuccess = 0x01;
constexpr std::uint8_t kWriteFail = 0x03;
constexpr std::uint8_t kInvalidAddress = 0x04;
constexpr std::uint8_t kWriteDisabled = 0x05;
constexpr std::uint8_t kWrongStartByte = 0x06;
constexpr std::uint8_t kBusOverRun = 0x07;
constexpr std::uint8_t kMaxLength = 0x08;
constexpr std::uint8_t kMinLength = 0x09;
constexpr std::uint8_t kReceiveCharacterTimeout = 0x0A;
constexpr std::size_t kMaxTransfer = 128;

// Page 0 registers (Table 4-2).
constexpr std::uint8_t kPageId = 0x07;
constexpr std::uint8_t kEul = 0x1A;
constexpr std::uint8_t kQua = 0x20;
constexpr std::uint8_t kTemp = 0x34;
constexpr std::uint8_t kCalibStat = 0x35;
constexpr std::uint8_t kSysStatus = 0x39;
constexpr std::uint8_t kUnitSel = 0x3B;
constexpr std::uint8_t kOprMode = 0x3D;
constexpr std::uint8_t kSysTrigger = 0x3F;
constexpr std::uint8_t kAxisMapConfig = 0x41;
constexpr std::uint8_t kAxisMapSign = 0x42;
constexpr std::uint8_t kProfileFirst = 0x55;
constexpr std::uint8_t kProfileLast = 0x6A;
constexpr std::uint8_t kOutputFirst = 0x08;  // ACC_DATA .. GRV_DATA, TEMP
constexpr std::uint8_t kOutputLast = 0x34;
constexpr std::uint8_t kAcc = 0x08;
constexpr std::uint8_t kMag = 0x0E;
constexpr std::uint8_t kGyr = 0x14;
constexpr std::uint8_t kLia = 0x28;
constexpr std::uint8_t kGrv = 0x2E;

// UNIT_SEL bits (section 3.6.1, Table 3-11; 3.6.2, Table 3-12).
constexpr std::uint8_t kUnitAccMg = 0x01;
constexpr std::uint8_t kUnitGyrRps = 0x02;
constexpr std::uint8_t kUnitEulRad = 0x04;
constexpr std::uint8_t kUnitTempF = 0x10;
constexpr std::uint8_t kUnitAndroid = 0x80;

// Operation modes (Table 3-5).
constexpr std::uint8_t kConfigMode = 0x00;
constexpr std::uint8_t kImu = 0x08;
constexpr std::uint8_t kCompass = 0x09;
constexpr std::uint8_t kM4g = 0x0A;
constexpr std::uint8_t kNdofFmcOff = 0x0B;
constexpr std::uint8_t kNdof = 0x0C;

constexpr double kFusionPeriod_s = 0.01;  // 100 Hz (Table 3-5)
constexpr double kBoot_s = 0.650;         // POR time
constexpr double kTemperature_c = 23.0;
constexpr double kStandardGravity_m_s2 = 9.80665;

// Output representations (sections 3.6.5.1-3.6.5.8).
constexpr double kAccLsbPerMps2 = 100.0;  // also LIA, GRV; 1 mg = 1 LSB
constexpr double kMagLsbPerUt = 16.0;
constexpr double kGyrLsbPerDps = 16.0;
constexpr double kGyrLsbPerRps = 900.0;
constexpr double kEulLsbPerDeg = 16.0;
constexpr double kEulLsbPerRad = 900.0;
constexpr double kQuaLsb = 16384.0;  // 2^14

bool is_fusion(std::uint8_t m) noexcept {
  return m >= kImu && m <= kNdof;
}
// Which sensors each operation mode runs (Table 3-5: ACCONLY 1, MAGONLY
// 2, GYROONLY 3, ACCMAG 4, ACCGYRO 5, MAGGYRO 6, AMG 7, IMU 8, COMPASS 9,
// M4G 10, NDOF_FMC_OFF 11, NDOF 12).
bool uses_acc(std::uint8_t m) noexcept {
  return m == 1 || m == 4 || m == 5 || m == 7 || (m >= kImu && m <= kNdof);
}
bool uses_mag(std::uint8_t m) noexcept {
  return m == 2 || m == 4 || m == 6 || m == 7 || m == kCompass || m == kM4g || m == kNdofFmcOff ||
         m == kNdof;
}
bool uses_gyro(std::uint8_t m) noexcept {
  return m == 3 || m == 5 || m == 6 || m == 7 || m == kImu || m == kNdofFmcOff || m == kNdof;
}

// Table 3-6: 7 ms out of CONFIG, 19 ms into it. Between two operation modes
// the table gives nothing: the 19 ms of passing through CONFIG is assumed.
double switch_time_s(std::uint8_t from) noexcept {
  return from == kConfigMode ? 0.007 : 0.019;
}

std::uint8_t calibration_level(double t_s, double full_s) noexcept {
  const double level = std::floor(3.0 * t_s / full_s + 1e-9);
  return static_cast<std::uint8_t>(std::clamp(level, 0.0, 3.0));
}

void put_le16(std::array<std::uint8_t, 128>& regs, std::uint8_t at, std::int16_t v) noexcept {
  const auto u = static_cast<std::uint16_t>(v);
  regs[at] = static_cast<std::uint8_t>(u & 0xFFU);
  regs[at + 1U] = static_cast<std::uint8_t>(u >> 8U);
}

std::int16_t quantise(double v, double lsb_per_unit) noexcept {
  const double r = std::round(v * lsb_per_unit);
  return static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
}

void put_vector(std::array<std::uint8_t, 128>& regs, std::uint8_t at, const Eigen::Vector3d& v,
                double lsb_per_unit) noexcept {
  for (std::uint8_t i = 0; i < 3; ++i) {
    put_le16(regs, static_cast<std::uint8_t>(at + 2 * i), quantise(v[i], lsb_per_unit));
  }
}

void clear_vector(std::array<std::uint8_t, 128>& regs, std::uint8_t at) noexcept {
  std::fill(regs.begin() + at, regs.begin() + at + 6, 0);
}

// The earth frame of the fusion output (section 3.6.5; Table 3-13, and the
// heading reference of section 3.4's default placement): X east, Y magnetic
// north, Z up against gravity. The simulator's world is Y up; its +X
// points at heading h (clockwise from magnetic north, seen from above), so
// world X -> (sin h, cos h, 0), world Y -> (0, 0, 1), world Z = X x Y ->
// (cos h, -sin h, 0).
Rotation earth_from_world(double world_x_heading_rad) noexcept {
  const double sh = std::sin(world_x_heading_rad);
  const double ch = std::cos(world_x_heading_rad);
  Eigen::Matrix3d m;
  m << sh, 0.0, ch,  //
      ch, 0.0, -sh,  //
      0.0, 1.0, 0.0;
  return Rotation::from_unit(Eigen::Quaterniond(m).normalized());
}

// Euler angles of a fused orientation q (earth <- sensor), section 3.6.5.4
// with the conventions of Table 3-13. The datasheet gives the ranges and
// the senses, not the sequence: taken as q = Rz(yaw) Ry(roll) Rx(pitch)
// (the table's heading, roll and pitch ranges: 0..360, +-90, +-180), with
// "clockwise" seen from the positive end of each axis. Heading turns
// clockwise seen from above, so heading = -yaw, wrapped to [0, 360) deg;
// pitch decreases turning clockwise in the Android format (UNIT_SEL bit 7,
// the reset value) and increases in the Windows format; roll is the same
// in both. Returns heading, roll, pitch in radians.
Eigen::Vector3d bno055_euler_rad(const Rotation& q, bool android) noexcept {
  const Eigen::Matrix3d m = q.matrix();
  const double yaw = std::atan2(m(1, 0), m(0, 0));
  const double roll = std::asin(std::clamp(-m(2, 0), -1.0, 1.0));
  const double pitch = std::atan2(m(2, 1), m(2, 2));
  double heading = -yaw;
  if (heading < 0.0) {
    heading += 2.0 * std::numbers::pi;
  }
  return {heading, roll, android ? pitch : -pitch};
}

Error config_error(ErrorCode code, const std::string& what) {
  return Error{code, "simulated BNO055: " + what};
}

Status check_range(double v, double lo, double hi, bool open_low, const char* name) {
  if (!std::isfinite(v)) {
    return config_error(ErrorCode::non_finite, std::string(name) + " is not finite");
  }
  if ((open_low ? !(v > lo) : v < lo) || v > hi) {
    return config_error(ErrorCode::out_of_range, std::string(name) + " must lie in " +
                                                     (open_low ? "(" : "[") + std::to_string(lo) +
                                                     ", " + std::to_string(hi) + "], got " +
                                                     std::to_string(v));
  }
  return {};
}

}  // namespace

Status Bno055Device::check(const Bno055DeviceConfig& c) {
  const std::array<Status, 13> checks{
      check_range(c.faults.noise_deg_rms, 0.0, 45.0, false, "faults.noise_deg_rms"),
      check_range(c.faults.overrun_rate, 0.0, 1.0, false, "faults.overrun_rate"),
      check_range(c.rest_jitter_deg_rms, 0.0, 45.0, false, "rest_jitter_deg_rms"),
      check_range(c.char_timeout_s, 0.0, 1.0, true, "char_timeout_s"),
      check_range(c.reply_delay_s, 0.0, 0.1, false, "reply_delay_s"),
      check_range(c.gyr_calibrated_after_s, 0.0, 3600.0, true, "gyr_calibrated_after_s"),
      check_range(c.acc_calibrated_after_s, 0.0, 3600.0, true, "acc_calibrated_after_s"),
      check_range(c.mag_calibrated_after_s, 0.0, 3600.0, true, "mag_calibrated_after_s"),
      check_range(c.restored_calibrated_after_s, 0.0, 3600.0, true, "restored_calibrated_after_s"),
      check_range(c.world_x_heading_deg, 0.0, 360.0, false, "world_x_heading_deg"),
      check_range(c.mag_field_uT, 0.0, 1000.0, true, "mag_field_uT"),
      check_range(c.mag_inclination_deg, -90.0, 90.0, false, "mag_inclination_deg"),
      c.faults.overrun_every_nth_read && *c.faults.overrun_every_nth_read == 0
          ? Status(config_error(ErrorCode::out_of_range,
                                "faults.overrun_every_nth_read must be at least 1"))
          : Status{}};
  for (const Status& s : checks) {
    if (!s) {
      return s;
    }
  }
  return {};
}

Bno055Device::Bno055Device(SimImu& imu, const Bno055DeviceConfig& config)
    : imu_(imu), config_(config), rng_(config.seed) {
  const auto clamp = [](double v, double lo, double hi) {
    return std::isfinite(v) ? std::clamp(v, lo, hi) : lo;
  };
  config_.rest_jitter_deg_rms = clamp(config_.rest_jitter_deg_rms, 0.0, 45.0);
  config_.char_timeout_s = clamp(config_.char_timeout_s, 1e-4, 1.0);
  config_.reply_delay_s = clamp(config_.reply_delay_s, 0.0, 0.1);
  for (double* t : {&config_.gyr_calibrated_after_s, &config_.acc_calibrated_after_s,
                    &config_.mag_calibrated_after_s, &config_.restored_calibrated_after_s}) {
    *t = clamp(*t, 1e-3, 3600.0);
  }
  config_.world_x_heading_deg = clamp(config_.world_x_heading_deg, 0.0, 360.0);
  config_.mag_field_uT = clamp(config_.mag_field_uT, 1e-3, 1000.0);
  config_.mag_inclination_deg = clamp(config_.mag_inclination_deg, -90.0, 90.0);
  q_earth_world_ = earth_from_world(deg_to_rad(config_.world_x_heading_deg));
  // The field points north and down by the inclination (Z is up).
  const double incl = deg_to_rad(config_.mag_inclination_deg);
  mag_earth_uT_ = config_.mag_field_uT * Eigen::Vector3d(0.0, std::cos(incl), -std::sin(incl));
  set_faults(config.faults);
  reset_registers();
}

void Bno055Device::set_faults(const Bno055DeviceFaults& faults) noexcept {
  faults_ = faults;
  faults_.noise_deg_rms =
      std::isfinite(faults.noise_deg_rms) ? std::clamp(faults.noise_deg_rms, 0.0, 45.0) : 0.0;
  faults_.overrun_rate =
      std::isfinite(faults.overrun_rate) ? std::clamp(faults.overrun_rate, 0.0, 1.0) : 0.0;
  if (faults_.overrun_every_nth_read && *faults_.overrun_every_nth_read == 0) {
    faults_.overrun_every_nth_read.reset();
  }
}

// Table 4-2 (page 0) and 4-3 (page 1) reset values.
void Bno055Device::reset_registers() {
  page0_.fill(0);
  page1_.fill(0);
  page0_[0x00] = 0xA0;  // CHIP_ID
  page0_[0x01] = 0xFB;  // ACC_ID
  page0_[0x02] = 0x32;  // MAG_ID
  page0_[0x03] = 0x0F;  // GYR_ID
  page0_[0x04] = 0x11;  // SW_REV_ID_LSB
  page0_[0x05] = 0x03;  // SW_REV_ID_MSB
  page0_[0x06] = 0x15;  // BL_REV_ID
  page0_[0x36] = 0x0F;  // ST_RESULT: all self tests passed
  page0_[kUnitSel] = 0x80;
  page0_[kAxisMapConfig] = 0x24;
  page0_[kAxisMapSign] = 0x00;
  // SIC_MATRIX: identity in 2^14 units (0x43..0x54, elements 0, 4, 8).
  for (const std::uint8_t at : {std::uint8_t{0x43}, std::uint8_t{0x4B}, std::uint8_t{0x53}}) {
    put_le16(page0_, at, 0x4000);
  }
  page1_[kPageId] = 1;
  page1_[0x08] = 0x0D;  // ACC_Config
  page1_[0x09] = 0x6B;  // MAG_Config
  page1_[0x0A] = 0x38;  // GYR_Config_0
  // UNIQUE_ID (0x50..0x5F): fixed per seed.
  std::mt19937_64 id(config_.seed ^ 0xB055ULL);
  for (std::uint8_t r = 0x50; r <= 0x5F; ++r) {
    page1_[r] = static_cast<std::uint8_t>(id() & 0xFFU);
  }
  page_ = 0;
  mode_ = kConfigMode;
  pending_mode_ = kConfigMode;
  switch_done_s_.reset();
  q_chip_remapped_ = Rotation::identity();
  q_raw_ = {};
  fusion_time_s_ = 0.0;
  profile_restored_ = false;
  learned_written_ = false;
}

Bno055Device::Access Bno055Device::access(int page, std::uint8_t reg) const noexcept {
  if (reg == kPageId) {
    return Access::any_mode;
  }
  if (page == 0) {
    if (reg <= 0x06 || (reg >= 0x08 && reg <= 0x3A)) {
      return Access::read_only;
    }
    if (reg == kOprMode || reg == kSysTrigger) {
      return Access::any_mode;
    }
    if (reg == kUnitSel || reg == 0x3E || reg == 0x40 || (reg >= 0x41 && reg <= kProfileLast)) {
      return Access::config_only;
    }
    return Access::reserved;  // 0x3C, 0x6B..0x7F
  }
  if (reg == 0x0F || reg == 0x10) {
    return Access::any_mode;  // INT_MSK, INT_EN
  }
  if ((reg >= 0x08 && reg <= 0x0D) || (reg >= 0x11 && reg <= 0x1F)) {
    return Access::config_only;
  }
  if (reg >= 0x50 && reg <= 0x5F) {
    return Access::read_only;  // UNIQUE_ID
  }
  return Access::reserved;
}

std::uint8_t Bno055Device::register_value(int page, std::uint8_t reg) const noexcept {
  if (reg >= 128 || access(page, reg) == Access::reserved) {
    return 0;
  }
  return page == 0 ? page0_[reg] : page1_[reg];
}

std::array<std::uint8_t, 22> Bno055Device::profile() const noexcept {
  std::array<std::uint8_t, 22> p{};
  std::copy_n(page0_.begin() + kProfileFirst, p.size(), p.begin());
  return p;
}

std::array<std::int16_t, 4> Bno055Device::quaternion_raw() const noexcept {
  return q_raw_;
}

// Time ---------------------------------------------------------------------------

void Bno055Device::advance(double t_s) {
  if (!(t_s > now_s_)) {
    return;
  }
  if (boot_done_s_) {
    if (t_s < *boot_done_s_) {
      now_s_ = t_s;
      return;
    }
    boot_done_s_.reset();
    reset_registers();
  }
  if (switch_done_s_ && t_s >= *switch_done_s_) {
    const double at = *switch_done_s_;
    switch_done_s_.reset();
    if (is_fusion(mode_)) {
      fusion_time_s_ += std::max(0.0, at - now_s_);
    }
    now_s_ = std::max(now_s_, at);
    apply_mode(pending_mode_, at);
  }
  if (is_fusion(mode_)) {
    fusion_time_s_ += t_s - now_s_;
    update_calibration();
  }
  if (mode_ != kConfigMode && t_s >= next_fusion_s_) {
    update_outputs();
    const double steps = std::floor((t_s - next_fusion_s_) / kFusionPeriod_s) + 1.0;
    next_fusion_s_ += steps * kFusionPeriod_s;
  }
  now_s_ = t_s;
}

void Bno055Device::apply_mode(std::uint8_t mode, double t_s) {
  mode_ = mode;
  page0_[kOprMode] = mode;
  if (mode == kConfigMode) {
    // Section 3.3.1: in CONFIG mode all output data is reset to zero.
    std::fill(page0_.begin() + kOutputFirst, page0_.begin() + kOutputLast + 1, 0);
    q_raw_ = {};
    page0_[kSysStatus] = 0;  // idle
    return;
  }
  page0_[kSysStatus] = is_fusion(mode) ? 5 : 6;
  next_fusion_s_ = t_s + kFusionPeriod_s;
  // Section 3.6.5.8, Table 3-37: 1 LSB = 1 deg C, or 2 deg F.
  page0_[kTemp] = static_cast<std::uint8_t>(
      (page0_[kUnitSel] & kUnitTempF) != 0 ? std::lround((kTemperature_c * 9.0 / 5.0 + 32.0) / 2.0)
                                           : std::lround(kTemperature_c));
}

void Bno055Device::update_calibration() {
  const auto level = [&](double full_s) {
    return calibration_level(fusion_time_s_,
                             profile_restored_ ? config_.restored_calibrated_after_s : full_s);
  };
  const std::uint8_t gyr = uses_gyro(mode_) ? level(config_.gyr_calibrated_after_s) : 0;
  const std::uint8_t acc = level(config_.acc_calibrated_after_s);
  const std::uint8_t mag = uses_mag(mode_) ? level(config_.mag_calibrated_after_s) : 0;
  std::uint8_t sys = acc;
  if (uses_gyro(mode_)) {
    sys = std::min(sys, gyr);
  }
  if (uses_mag(mode_)) {
    sys = std::min(sys, mag);
  }
  page0_[kCalibStat] = static_cast<std::uint8_t>((sys << 6U) | (gyr << 4U) | (acc << 2U) | mag);
  if (sys == 3 && !profile_restored_ && !learned_written_) {
    std::copy(config_.learned_profile.begin(), config_.learned_profile.end(),
              page0_.begin() + kProfileFirst);
    learned_written_ = true;
  }
}

Rotation Bno055Device::draw_noise() {
  const double sigma_deg = std::hypot(config_.rest_jitter_deg_rms, faults_.noise_deg_rms);
  if (sigma_deg == 0.0) {
    return Rotation::identity();
  }
  const double sigma_rad = deg_to_rad(sigma_deg);
  const double x = normal_(rng_);
  const double y = normal_(rng_);
  const double z = normal_(rng_);
  const Eigen::Vector3d v = sigma_rad * Eigen::Vector3d(x, y, z);
  const double angle = v.norm();
  if (angle == 0.0) {
    return Rotation::identity();
  }
  return Rotation::from_unit_axis_angle(v / angle, angle);
}

// The data registers at each 100 Hz update, in the remapped axes (section
// 3.4) and the units UNIT_SEL picks (3.6.1): ACC, MAG, GYR (3.6.5.1-3) of
// the sensors the mode runs (Table 3-5), and in fusion modes EUL (3.6.5.4),
// QUA (3.6.5.5), LIA (3.6.5.6) and GRV (3.6.5.7). They are consistent with
// the orientation the chip reports (q, earth <- remapped, with the device's
// noise): GRV = q^-1 (0, 0, g), LIA = q^-1 a_earth (the sensor's true
// linear acceleration), ACC = LIA + GRV (so LIA = ACC - GRV, as the fusion
// defines them), MAG = q^-1 m_earth, GYR = the true angular rate.
void Bno055Device::update_outputs() {
  if (faults_.frozen) {
    return;
  }
  const std::optional<OrientationSample> s = imu_.read();
  if (!s) {
    return;  // no sample yet (or the SimImu is faulted): the output holds
  }
  ++counters_.fusion_updates;
  const Rotation q = q_earth_world_ * s->q_world_imu * draw_noise() * q_chip_remapped_;
  const ImuMotion motion = imu_.motion_at(imu_.measured_s(s->t_s));
  const Rotation q_remapped_earth = q.inverse();
  const std::uint8_t units = page0_[kUnitSel];

  const Eigen::Vector3d grv = q_remapped_earth * Eigen::Vector3d(0.0, 0.0, kStandardGravity_m_s2);
  const Eigen::Vector3d lia = q_remapped_earth * (q_earth_world_ * motion.accel_world_m_s2);
  const double acc_lsb =
      (units & kUnitAccMg) != 0 ? 1000.0 / kStandardGravity_m_s2 : kAccLsbPerMps2;
  const double gyr_lsb =
      (units & kUnitGyrRps) != 0 ? kGyrLsbPerRps : kGyrLsbPerDps * 180.0 / std::numbers::pi;
  if (uses_acc(mode_)) {
    put_vector(page0_, kAcc, lia + grv, acc_lsb);
  } else {
    clear_vector(page0_, kAcc);
  }
  if (uses_mag(mode_)) {
    put_vector(page0_, kMag, q_remapped_earth * mag_earth_uT_, kMagLsbPerUt);
  } else {
    clear_vector(page0_, kMag);
  }
  if (uses_gyro(mode_)) {
    put_vector(page0_, kGyr, q_chip_remapped_.inverse() * motion.omega_imu_rad_s, gyr_lsb);
  } else {
    clear_vector(page0_, kGyr);
  }
  if (!is_fusion(mode_)) {
    return;  // fusion data reads zero (3.6.5.4-3.6.5.7: fusion modes only)
  }
  put_vector(page0_, kLia, lia, acc_lsb);
  put_vector(page0_, kGrv, grv, acc_lsb);
  q_raw_ = {quantise(q.w(), kQuaLsb), quantise(q.x(), kQuaLsb), quantise(q.y(), kQuaLsb),
            quantise(q.z(), kQuaLsb)};
  for (std::size_t i = 0; i < 4; ++i) {
    put_le16(page0_, static_cast<std::uint8_t>(kQua + 2 * i), q_raw_[i]);
  }
  const Eigen::Vector3d eul = bno055_euler_rad(q, (units & kUnitAndroid) != 0);
  const bool radians = (units & kUnitEulRad) != 0;
  const double lsb = radians ? kEulLsbPerRad : kEulLsbPerDeg * 180.0 / std::numbers::pi;
  std::int16_t heading = quantise(eul[0], lsb);
  if (static_cast<double>(heading) / lsb >= 2.0 * std::numbers::pi) {
    heading = 0;  // 359.97 deg rounds to 360.0: the range is [0, 360)
  }
  put_le16(page0_, kEul, heading);
  put_le16(page0_, kEul + 2, quantise(eul[1], lsb));
  put_le16(page0_, kEul + 4, quantise(eul[2], lsb));
}

// Section 3.4: remapped axis i = sign_i * chip axis (config field i).
void Bno055Device::recompute_remap() {
  const std::uint8_t c = page0_[kAxisMapConfig];
  const std::uint8_t s = page0_[kAxisMapSign];
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const auto chip_axis = static_cast<int>((c >> (2U * static_cast<unsigned>(i))) & 3U);
    const bool negative = ((s >> static_cast<unsigned>(2 - i)) & 1U) != 0;
    m(chip_axis, i) = negative ? -1.0 : 1.0;
  }
  if (m.determinant() > 0.0) {
    q_chip_remapped_ = Rotation::from_unit(Eigen::Quaterniond(m).normalized());
  } else {
    // A mirrored frame: the chip's fusion output would be meaningless. Model
    // it as the proper part with the reflection ignored (a driver never
    // sends this).
    q_chip_remapped_ = Rotation::from_unit(Eigen::Quaterniond(-m).normalized());
  }
}

// The UART protocol (section 4.7) ---------------------------------------------------

void Bno055Device::reply_status(std::uint8_t status, ReplySink& out) {
  const std::array<std::uint8_t, 2> r{kStatus, status};
  out.send(r, config_.reply_delay_s);
  ++counters_.status_replies[status];
}

void Bno055Device::receive(std::uint8_t byte, double t_s, ReplySink& out) {
  advance(t_s);
  if (boot_done_s_) {
    return;  // booting: the UART is not listening
  }
  if (parse_ == Parse::discarding) {
    if (t_s - last_byte_s_ < config_.char_timeout_s) {
      last_byte_s_ = t_s;
      return;
    }
    parse_ = Parse::idle;
  }
  last_byte_s_ = t_s;
  switch (parse_) {
    case Parse::idle:
      if (byte != kStart) {
        reply_status(kWrongStartByte, out);
        parse_ = Parse::discarding;
        return;
      }
      parse_ = Parse::command;
      return;
    case Parse::command:
      if (byte != kWrite && byte != kRead) {
        reply_status(kWrongStartByte, out);
        parse_ = Parse::discarding;
        return;
      }
      is_write_ = byte == kWrite;
      parse_ = Parse::reg;
      return;
    case Parse::reg:
      reg_ = byte;
      parse_ = Parse::length;
      return;
    case Parse::length:
      length_ = byte;
      if (length_ == 0) {
        ++counters_.requests;
        reply_status(kMinLength, out);
        parse_ = Parse::idle;
        return;
      }
      if (length_ > kMaxTransfer) {
        ++counters_.requests;
        reply_status(kMaxLength, out);
        // A write's data bytes are still coming: drop them.
        parse_ = is_write_ ? Parse::discarding : Parse::idle;
        return;
      }
      if (!is_write_) {
        parse_ = Parse::idle;
        complete_read(out);
        return;
      }
      data_.clear();
      parse_ = Parse::data;
      return;
    case Parse::data:
      data_.push_back(byte);
      if (data_.size() == length_) {
        parse_ = Parse::idle;
        complete_write(t_s, out);
      }
      return;
    case Parse::discarding:
      return;
  }
}

void Bno055Device::tick(double t_s, ReplySink& out) {
  advance(t_s);
  if (boot_done_s_) {
    return;
  }
  const bool mid_packet = parse_ == Parse::command || parse_ == Parse::reg ||
                          parse_ == Parse::length || parse_ == Parse::data;
  if (mid_packet && t_s - last_byte_s_ > config_.char_timeout_s) {
    ++counters_.requests;
    reply_status(kReceiveCharacterTimeout, out);
    parse_ = Parse::idle;
  } else if (parse_ == Parse::discarding && t_s - last_byte_s_ >= config_.char_timeout_s) {
    parse_ = Parse::idle;
  }
}

void Bno055Device::complete_read(ReplySink& out) {
  ++counters_.requests;
  ++counters_.reads;
  ++reads_seen_;
  if (switching()) {
    reply_status(kBusOverRun, out);
    return;
  }
  const bool nth =
      faults_.overrun_every_nth_read && reads_seen_ % *faults_.overrun_every_nth_read == 0;
  const bool drawn = faults_.overrun_rate > 0.0 && uniform_(rng_) < faults_.overrun_rate;
  if (nth || drawn) {
    ++counters_.overruns_injected;
    reply_status(kBusOverRun, out);
    return;
  }
  // One rule for reserved registers, single reads and spanning ones alike
  // (the datasheet is silent): a read that touches any is refused with
  // 04 invalid address and returns nothing. Stricter than any chip can be,
  // so a driver that passes here never depends on what a reserved
  // register holds. Writes follow the same rule (complete_write).
  bool reserved = reg_ + length_ > 128;
  for (std::size_t i = 0; i < length_ && !reserved; ++i) {
    reserved = access(page_, static_cast<std::uint8_t>(reg_ + i)) == Access::reserved;
  }
  if (reserved) {
    reply_status(kInvalidAddress, out);
    return;
  }
  std::array<std::uint8_t, 2 + kMaxTransfer> r{};
  r[0] = kReadOk;
  r[1] = static_cast<std::uint8_t>(length_);
  for (std::size_t i = 0; i < length_; ++i) {
    r[2 + i] = register_value(page_, static_cast<std::uint8_t>(reg_ + i));
  }
  out.send(std::span<const std::uint8_t>(r.data(), 2 + length_), config_.reply_delay_s);
}

void Bno055Device::complete_write(double t_s, ReplySink& out) {
  ++counters_.requests;
  ++counters_.writes;
  if (switching()) {
    reply_status(kBusOverRun, out);
    return;
  }
  if (reg_ + length_ > 128) {
    reply_status(kInvalidAddress, out);
    return;
  }
  // Check every register before changing any.
  std::uint8_t verdict = kWriteSuccess;
  for (std::size_t i = 0; i < length_ && verdict != kInvalidAddress; ++i) {
    const auto r = static_cast<std::uint8_t>(reg_ + i);
    const std::uint8_t v = data_[i];
    switch (access(page_, r)) {
      case Access::reserved:
        verdict = kInvalidAddress;
        break;
      case Access::read_only:
        if (verdict == kWriteSuccess || verdict == kWriteFail) {
          verdict = kWriteDisabled;
        }
        break;
      case Access::config_only:
        if (mode_ != kConfigMode && verdict == kWriteSuccess) {
          verdict = kWriteFail;
        }
        break;
      case Access::any_mode:
        if (verdict == kWriteSuccess &&
            ((r == kPageId && v > 1) || (page_ == 0 && r == kOprMode && v > kNdof))) {
          verdict = kWriteFail;
        }
        break;
    }
  }
  if (verdict != kWriteSuccess) {
    reply_status(verdict, out);
    return;
  }
  bool reset = false;
  const int page = page_;  // a PAGE_ID write within the request applies after it
  std::array<std::uint8_t, 128>& regs = page == 0 ? page0_ : page1_;
  for (std::size_t i = 0; i < length_; ++i) {
    const auto r = static_cast<std::uint8_t>(reg_ + i);
    const std::uint8_t v = data_[i];
    if (r == kPageId) {
      page0_[kPageId] = v;
      page1_[kPageId] = v;
      page_ = v;
      continue;
    }
    if (page != 0) {
      regs[r] = v;
      continue;
    }
    switch (r) {
      case kOprMode:
        if (v != mode_) {
          pending_mode_ = v;
          switch_done_s_ = t_s + switch_time_s(mode_);
        }
        break;
      case kSysTrigger:
        reset = reset || (v & 0x20U) != 0;  // RST_SYS; the other bits act at once here
        break;
      case kAxisMapConfig: {
        // Section 3.4: a configuration with one axis twice (or the invalid
        // value 3) is not taken.
        const unsigned x = v & 3U;
        const unsigned y = (v >> 2U) & 3U;
        const unsigned z = (v >> 4U) & 3U;
        if (x != 3 && y != 3 && z != 3 && x != y && x != z && y != z) {
          regs[r] = static_cast<std::uint8_t>(v & 0x3FU);
        }
        recompute_remap();
        break;
      }
      case kAxisMapSign:
        regs[r] = static_cast<std::uint8_t>(v & 0x07U);
        recompute_remap();
        break;
      default:
        regs[r] = v;
        if (r >= kProfileFirst && r <= kProfileLast) {
          profile_restored_ = true;
        }
        break;
    }
  }
  reply_status(kWriteSuccess, out);
  if (reset) {
    boot_done_s_ = t_s + kBoot_s;
    parse_ = Parse::idle;
  }
}

}  // namespace swingspin::sim::wire
