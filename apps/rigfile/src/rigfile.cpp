#include "swingspin/rigfile/rigfile.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <toml++/toml.h>
#include <Eigen/Geometry>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/core/framed_vector.hpp"
#include "swingspin/core/quaternion.hpp"
#include "swingspin/core/rotation.hpp"
#include "toml_fields.hpp"

#ifndef SWINGSPIN_SOURCE_RIGS_DIR
#error "SWINGSPIN_SOURCE_RIGS_DIR must name the source tree's rigs/ folder"
#endif

namespace swingspin::rigfile {
namespace {

using detail::format_number;
using detail::TableReader;

constexpr std::string_view kDefaultRigFile = "gimbal_yxy.toml";

// Hand-typed unit vectors and quaternions: unit length (and frame vectors
// perpendicular) within this; seven significant digits are enough.
constexpr double kUnitTolerance = 1e-6;
// Adjacent axes count as parallel below this sine of their angle, as in
// make_mechanism.
constexpr double kParallelSine = 1e-6;
// Lengths above this are a unit slip (centimetres for metres).
constexpr double kMaxLength_m = 2.0;
// Joint limits lie strictly within +-360 degrees (check_rig's rule).
constexpr double kMaxLimit_deg = 360.0;
// Rounding allowed when joint limits map exactly onto the servo's ends.
constexpr double kUnitsSlack = 1e-9;
// Physical ranges (rigs/README.md, "Plausible values"): outside them a value
// is a slip of the keyboard or of the unit, not a servo.
// Servo units per joint degree: a hobby servo turns about 0.1 deg per us
// (10 us/deg), a Dynamixel 11.4 counts/deg; gearing moves that by a factor
// of ten or so either way. Below 0.1 one unit of the servo is more than 10
// deg of the joint, which cannot be positioned.
constexpr double kMinPerDeg = 0.1;
constexpr double kMaxPerDeg = 1000.0;
// Joint speed: the fastest hobby servos turn 60 deg in 0.03 s (2000 deg/s).
constexpr double kMinSpeed_deg_s = 0.1;
constexpr double kMaxSpeed_deg_s = 3600.0;
// Joint acceleration: 2000 deg/s reached within 2 ms.
constexpr double kMinAccel_deg_s2 = 1.0;
constexpr double kMaxAccel_deg_s2 = 1e6;

struct BusInfo {
  BusKind kind;
  std::string_view name;
  std::string_view address_key;  // "channel" or "id"
  std::string_view other_key;    // the address key this bus does not use
  std::int64_t max_address;
  std::string_view unit;
  // The widest servo range accepted: beyond it is a typo, not a servo.
  double min_units;
  double max_units;
};

// Bridge PWM channels: 0..15 until the bridge firmware (a later issue) fixes
// its count. Maestro: the
// Mini Maestro 24 has channels 0..23. Dynamixel Protocol 2.0: ids 0..252
// (253 reserved, 254 broadcast); X-series position mode 0..4095 counts.
// Pulses: 200..3000 us is wider than any hobby servo's extended 500..2500.
constexpr std::array<BusInfo, 3> kBuses{{
    {BusKind::bridge_pwm, "bridge_pwm", "channel", "id", 15, "us", 200.0, 3000.0},
    {BusKind::maestro, "maestro", "channel", "id", 23, "us", 200.0, 3000.0},
    {BusKind::dynamixel, "dynamixel", "id", "channel", 252, "counts", 0.0, 4095.0},
}};

std::string vector_text(const Eigen::Vector3d& v) {
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + string.
  std::string out(1, '[');
  out += format_number(v.x());
  out += ", ";
  out += format_number(v.y());
  out += ", ";
  out += format_number(v.z());
  out += ']';
  return out;
}

struct ParsedServo {
  ServoMapping mapping;
  const BusInfo* bus = nullptr;
};

struct ParsedJoint {
  JointSpec spec;
  TableReader table;
  TableReader servo_table;
  const BusInfo* bus = nullptr;
};

Result<ParsedServo> read_servo(const TableReader& s, double min_deg, double max_deg) {
  if (auto keys = s.check_keys(
          {"bus", "channel", "id", "unit", "zero", "per_deg", "direction", "min", "max"});
      !keys) {
    return keys.error();
  }
  auto bus_name = s.string("bus");
  if (!bus_name) {
    return bus_name.error();
  }
  const auto* bus = std::find_if(kBuses.begin(), kBuses.end(),
                                 [&](const BusInfo& b) { return b.name == *bus_name; });
  if (bus == kBuses.end()) {
    return s.error(
        ErrorCode::out_of_range, "bus",
        "unknown bus \"" + *bus_name + R"("; expected "bridge_pwm", "maestro" or "dynamixel")");
  }
  const std::string address_key(bus->address_key);
  const std::string other_key(bus->other_key);
  if (s.has(other_key)) {
    return s.error(
        ErrorCode::parse, other_key,
        "a " + *bus_name + " servo is addressed by `" + address_key + "`, not `" + other_key + "`");
  }
  auto address = s.integer(address_key);
  if (!address) {
    return address.error();
  }
  if (*address < 0 || *address > bus->max_address) {
    return s.error(ErrorCode::out_of_range, address_key,
                   "must be 0.." + std::to_string(bus->max_address) + " on " + *bus_name +
                       ", got " + std::to_string(*address));
  }
  auto unit = s.string("unit");
  if (!unit) {
    return unit.error();
  }
  const std::string unit_name(bus->unit);
  if (*unit != bus->unit) {
    return s.error(ErrorCode::out_of_range, "unit",
                   "a " + *bus_name + " servo takes \"" + unit_name + "\", got \"" + *unit + "\"");
  }
  auto zero = s.number("zero");
  if (!zero) {
    return zero.error();
  }
  auto per_deg = s.number("per_deg");
  if (!per_deg) {
    return per_deg.error();
  }
  if (!(*per_deg > 0.0)) {
    return s.error(ErrorCode::out_of_range, "per_deg",
                   "must be positive (servo " + unit_name +
                       " per joint degree; the sign goes in "
                       "`direction`), got " +
                       format_number(*per_deg));
  }
  if (*per_deg < kMinPerDeg || *per_deg > kMaxPerDeg) {
    return s.error(ErrorCode::out_of_range, "per_deg",
                   "must lie within " + format_number(kMinPerDeg) + ".." +
                       format_number(kMaxPerDeg) + " " + unit_name + " per joint degree, got " +
                       format_number(*per_deg) + " (a hobby servo is about 10 us/deg, a " +
                       "Dynamixel 11.4 counts/deg)");
  }
  auto direction = s.integer_or("direction", 1);
  if (!direction) {
    return direction.error();
  }
  if (*direction != 1 && *direction != -1) {
    return s.error(ErrorCode::out_of_range, "direction",
                   "must be 1 or -1, got " + std::to_string(*direction));
  }
  auto min_units = s.number("min");
  if (!min_units) {
    return min_units.error();
  }
  auto max_units = s.number("max");
  if (!max_units) {
    return max_units.error();
  }
  const std::string accepted =
      format_number(bus->min_units) + ".." + format_number(bus->max_units) + " " + unit_name;
  const auto outside = [&](std::string_view key, double value) {
    return s.error(ErrorCode::out_of_range, key,
                   "must lie within " + accepted + " on " + *bus_name + ", got " +
                       format_number(value) + " " + unit_name);
  };
  if (*min_units < bus->min_units || *min_units > bus->max_units) {
    return outside("min", *min_units);
  }
  if (*max_units < bus->min_units || *max_units > bus->max_units) {
    return outside("max", *max_units);
  }
  if (!(*max_units > *min_units)) {
    return s.error(ErrorCode::out_of_range, "max",
                   "must be above servo.min (" + format_number(*min_units) + " " + unit_name +
                       "), got " + format_number(*max_units) + " " + unit_name);
  }
  const auto sign = static_cast<double>(*direction);
  const double at_min = *zero + sign * *per_deg * min_deg;
  const double at_max = *zero + sign * *per_deg * max_deg;
  const double low = std::min(at_min, at_max);
  const double high = std::max(at_min, at_max);
  const std::string mapped = "the joint limits " + format_number(min_deg) + ".." +
                             format_number(max_deg) + " deg map to " + format_number(low) + ".." +
                             format_number(high) + " " + unit_name;
  if (low < *min_units - kUnitsSlack) {
    return s.error(ErrorCode::out_of_range, "min",
                   mapped + ", below servo.min " + format_number(*min_units) + " " + unit_name);
  }
  if (high > *max_units + kUnitsSlack) {
    return s.error(ErrorCode::out_of_range, "max",
                   mapped + ", above servo.max " + format_number(*max_units) + " " + unit_name);
  }
  ServoMapping mapping;
  mapping.bus = bus->kind;
  mapping.channel = static_cast<int>(*address);
  mapping.units_per_rad = *per_deg / deg_to_rad(1.0);
  mapping.zero_units = *zero;
  mapping.direction = static_cast<int>(*direction);
  mapping.min_units = *min_units;
  mapping.max_units = *max_units;
  return ParsedServo{mapping, bus};
}

Result<ParsedJoint> read_joint(const TableReader& j) {
  if (auto keys = j.check_keys(
          {"name", "axis", "min_deg", "max_deg", "max_speed_deg_s", "max_accel_deg_s2", "servo"});
      !keys) {
    return keys.error();
  }
  auto name = j.string("name");
  if (!name) {
    return name.error();
  }
  if (name->empty()) {
    return j.error(ErrorCode::out_of_range, "name", "must not be empty");
  }
  auto axis = j.vector3("axis");
  if (!axis) {
    return axis.error();
  }
  if (axis->norm() == 0.0) {
    return j.error(ErrorCode::zero_length, "axis",
                   "must be a direction (a non-zero vector), got [0, 0, 0]");
  }
  auto min_deg = j.number("min_deg");
  if (!min_deg) {
    return min_deg.error();
  }
  auto max_deg = j.number("max_deg");
  if (!max_deg) {
    return max_deg.error();
  }
  if (!(*min_deg > -kMaxLimit_deg)) {
    return j.error(ErrorCode::out_of_range, "min_deg",
                   "must be above -360 deg, got " + format_number(*min_deg));
  }
  if (!(*max_deg < kMaxLimit_deg)) {
    return j.error(ErrorCode::out_of_range, "max_deg",
                   "must be below 360 deg, got " + format_number(*max_deg));
  }
  if (!(*max_deg > *min_deg)) {
    return j.error(ErrorCode::out_of_range, "max_deg",
                   "must be above min_deg (" + format_number(*min_deg) + " deg), got " +
                       format_number(*max_deg) + " deg");
  }
  auto speed = j.number("max_speed_deg_s");
  if (!speed) {
    return speed.error();
  }
  if (!(*speed >= kMinSpeed_deg_s && *speed <= kMaxSpeed_deg_s)) {
    return j.error(ErrorCode::out_of_range, "max_speed_deg_s",
                   "must lie within " + format_number(kMinSpeed_deg_s) + ".." +
                       format_number(kMaxSpeed_deg_s) + " deg/s, got " + format_number(*speed));
  }
  auto accel = j.number("max_accel_deg_s2");
  if (!accel) {
    return accel.error();
  }
  if (!(*accel >= kMinAccel_deg_s2 && *accel <= kMaxAccel_deg_s2)) {
    return j.error(ErrorCode::out_of_range, "max_accel_deg_s2",
                   "must lie within " + format_number(kMinAccel_deg_s2) + ".." +
                       format_number(kMaxAccel_deg_s2) + " deg/s^2, got " + format_number(*accel));
  }
  auto servo_table = j.table("servo");
  if (!servo_table) {
    return servo_table.error();
  }
  auto servo = read_servo(*servo_table, *min_deg, *max_deg);
  if (!servo) {
    return servo.error();
  }
  JointSpec spec;
  spec.name = *name;
  spec.axis_thorax = axis->normalized();
  spec.min_rad = deg_to_rad(*min_deg);
  spec.max_rad = deg_to_rad(*max_deg);
  spec.max_speed_rad_s = deg_to_rad(*speed);
  spec.max_accel_rad_s2 = deg_to_rad(*accel);
  spec.servo = servo->mapping;
  return ParsedJoint{std::move(spec), j, *servo_table, servo->bus};
}

Result<std::vector<ParsedJoint>> read_joints(const TableReader& root) {
  constexpr std::string_view kNeed = "a rig needs exactly three, in order from the thorax outwards";
  if (!root.has("joint")) {
    return root.error(ErrorCode::parse, "joint",
                      "missing: no [[joint]] tables; " + std::string(kNeed));
  }
  auto tables = root.tables("joint");
  if (!tables) {
    return tables.error();
  }
  if (tables->size() > 3) {
    return (*tables)[3].table_error(ErrorCode::parse,
                                    "a fourth [[joint]] table; " + std::string(kNeed));
  }
  if (tables->size() < 3) {
    const std::string what = "only " + std::to_string(tables->size()) + " [[joint]] table" +
                             (tables->size() == 1 ? "" : "s") + "; " + std::string(kNeed);
    if (tables->empty()) {
      return root.error(ErrorCode::parse, "joint", what);
    }
    return tables->back().table_error(ErrorCode::parse, what);
  }
  std::vector<ParsedJoint> joints;
  joints.reserve(3);
  for (const TableReader& t : *tables) {
    auto joint = read_joint(t);
    if (!joint) {
      return joint.error();
    }
    joints.push_back(std::move(*joint));
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (joints[i].spec.name == joints[k].spec.name) {
        return joints[i].table.error(ErrorCode::duplicate_name, "name",
                                     "\"" + joints[i].spec.name + "\" is also the name of joint[" +
                                         std::to_string(k + 1) + "]");
      }
      if (joints[i].bus == joints[k].bus &&
          joints[i].spec.servo.channel == joints[k].spec.servo.channel) {
        const std::string key(joints[i].bus->address_key);
        return joints[i].servo_table.error(ErrorCode::duplicate_name, key,
                                           std::string(joints[i].bus->name) + " " + key + " " +
                                               std::to_string(joints[i].spec.servo.channel) +
                                               " is also joint[" + std::to_string(k + 1) + "]'s");
      }
    }
  }
  for (std::size_t i = 0; i + 1 < joints.size(); ++i) {
    const Eigen::Vector3d& a = joints[i].spec.axis_thorax;
    const Eigen::Vector3d& b = joints[i + 1].spec.axis_thorax;
    if (a.cross(b).norm() < kParallelSine) {
      return joints[i + 1].table.error(
          ErrorCode::coplanar_frame, "axis",
          "is parallel to joint[" + std::to_string(i + 1) + "].axis " + vector_text(a) +
              ": adjacent axes must differ, or the mechanism has only two independent rotations");
    }
  }
  return joints;
}

Result<Rotation> read_humerus(const TableReader& root) {
  if (!root.has("humerus")) {
    return Rotation::identity();
  }
  auto h = root.table("humerus");
  if (!h) {
    return h.error();
  }
  if (auto keys = h->check_keys({"F1", "F2", "F3"}); !keys) {
    return keys.error();
  }
  Frame frame = Frame::standard();
  constexpr std::array<std::string_view, 3> kNames{"F1", "F2", "F3"};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string key(kNames[i]);
    auto v = h->vector3(key);
    if (!v) {
      return v.error();
    }
    const double length = v->norm();
    if (length == 0.0) {
      return h->error(ErrorCode::zero_length, key, "must be a unit vector, got [0, 0, 0]");
    }
    if (std::abs(length - 1.0) > kUnitTolerance) {
      return h->error(ErrorCode::not_rotation, key,
                      "must be a unit vector (the humerus frame is orthonormal), its length is " +
                          format_number(length));
    }
    frame.axis(static_cast<FrameAxis>(i)) = *v;
  }
  constexpr std::array<std::pair<std::size_t, std::size_t>, 3> kPairs{{{0, 1}, {0, 2}, {1, 2}}};
  for (const auto& [a, b] : kPairs) {
    const double cosine =
        frame.axis(static_cast<FrameAxis>(a)).dot(frame.axis(static_cast<FrameAxis>(b)));
    if (std::abs(cosine) > kUnitTolerance) {
      return h->error(ErrorCode::not_rotation, kNames[b],
                      "must be perpendicular to " + std::string(kNames[a]) +
                          " (the humerus frame is orthonormal); they meet at " +
                          format_number(rad_to_deg(std::acos(std::clamp(cosine, -1.0, 1.0)))) +
                          " deg");
    }
  }
  if (frame.triple_product() < 0.0) {
    return h->error(
        ErrorCode::reflection, "F3",
        "the frame is left-handed: F3 must be F1 x F2 = " + vector_text(frame.F1.cross(frame.F2)));
  }
  auto solution =
      solve_frames(Frame::standard(), frame, SolveOptions{FrameAxis::F2, kUnitTolerance});
  if (!solution) {
    return h->table_error(solution.error().code, solution.error().message);
  }
  if (!solution->exact) {
    return h->table_error(ErrorCode::not_rotation,
                          "F1, F2, F3 are not an orthonormal right-handed frame");
  }
  return solution->rotation;
}

Status read_sensor(const TableReader& root, RigDescription& rig) {
  if (!root.has("sensor")) {
    return {};
  }
  auto s = root.table("sensor");
  if (!s) {
    return s.error();
  }
  if (auto keys = s->check_keys({"quaternion", "axis", "angle_deg", "location_m"}); !keys) {
    return keys.error();
  }
  const bool axis_angle = s->has("axis") || s->has("angle_deg");
  if (s->has("quaternion") && axis_angle) {
    return s->error(ErrorCode::parse, s->has("axis") ? "axis" : "angle_deg",
                    "give the mounting either as quaternion or as axis + angle_deg, not both");
  }
  if (s->has("quaternion")) {
    auto q = s->numbers("quaternion", 4);
    if (!q) {
      return q.error();
    }
    const Quaternion value = Quaternion::from_wxyz((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
    const double norm = Eigen::Vector4d((*q)[0], (*q)[1], (*q)[2], (*q)[3]).norm();
    if (norm == 0.0) {
      return s->error(ErrorCode::zero_length, "quaternion",
                      "must be a unit quaternion [w, x, y, z], got [0, 0, 0, 0]");
    }
    if (std::abs(norm - 1.0) > kUnitTolerance) {
      return s->error(ErrorCode::not_unit, "quaternion",
                      "must be a unit quaternion [w, x, y, z] (to 7 digits; or give axis + "
                      "angle_deg), its norm is " +
                          format_number(norm));
    }
    auto r = Rotation::from_quaternion(value);
    if (!r) {
      return s->error(r.error().code, "quaternion", r.error().message);
    }
    rig.q_humerus_imu = *r;
  } else if (axis_angle) {
    auto axis = s->vector3("axis");
    if (!axis) {
      return axis.error();
    }
    auto angle_deg = s->number("angle_deg");
    if (!angle_deg) {
      return angle_deg.error();
    }
    if (axis->norm() == 0.0) {
      return s->error(ErrorCode::zero_length, "axis",
                      "must be a direction (a non-zero vector), got [0, 0, 0]");
    }
    auto r = Rotation::from_axis_angle(*axis, deg_to_rad(*angle_deg));
    if (!r) {
      return s->error(r.error().code, "axis", r.error().message);
    }
    rig.q_humerus_imu = *r;
  }
  if (s->has("location_m")) {
    auto p = s->vector3("location_m");
    if (!p) {
      return p.error();
    }
    if (p->norm() > kMaxLength_m) {
      return s->error(ErrorCode::out_of_range, "location_m",
                      "must lie within 2 m of the glenohumeral centre (metres, not cm), got " +
                          vector_text(*p));
    }
    rig.p_humerus_imu_m = *p;
  }
  return {};
}

Status read_rig_table(const TableReader& root, RigDescription& rig) {
  auto r = root.table("rig");
  if (!r) {
    return r.error();
  }
  if (auto keys = r->check_keys({"name", "description", "humerus_length_m"}); !keys) {
    return keys.error();
  }
  auto name = r->string("name");
  if (!name) {
    return name.error();
  }
  if (name->empty()) {
    return r->error(ErrorCode::out_of_range, "name", "must not be empty");
  }
  if (auto description = r->string_or("description", ""); !description) {
    return description.error();
  }
  auto length = r->number("humerus_length_m");
  if (!length) {
    return length.error();
  }
  if (!(*length > 0.0) || *length > kMaxLength_m) {
    return r->error(
        ErrorCode::out_of_range, "humerus_length_m",
        "must be above 0 and at most 2 m (metres, not cm), got " + format_number(*length));
  }
  rig.name = *name;
  rig.humerus_length_m = *length;
  return {};
}

// The text of a 1-based line, shortened, to show where a syntax error is.
std::string line_text(std::string_view text, std::uint32_t line) {
  std::size_t begin = 0;
  for (std::uint32_t n = 1; n < line && begin != std::string_view::npos; ++n) {
    begin = text.find('\n', begin);
    if (begin != std::string_view::npos) {
      ++begin;
    }
  }
  if (begin == std::string_view::npos || begin >= text.size()) {
    return {};
  }
  std::string_view rest = text.substr(begin);
  rest = rest.substr(0, rest.find_first_of("\r\n"));
  constexpr std::size_t kMaxShown = 60;
  std::string shown(rest.substr(0, kMaxShown));
  if (rest.size() > kMaxShown) {
    shown += "...";
  }
  return shown;
}

}  // namespace

Result<RigDescription> parse_rig(std::string_view toml_text, const std::string& source_name) {
  if (auto shape = detail::check_toml_shape(toml_text, source_name); !shape) {
    return shape.error();
  }
  toml::table document;
  try {
    document = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    const toml::source_position where = e.source().begin;
    std::string what = "TOML syntax error";
    if (where.column != 0) {
      what += " at column " + std::to_string(where.column);
    }
    what += ": ";
    what += e.description();
    if (const std::string shown = line_text(toml_text, where.line); !shown.empty()) {
      what += " (in `" + shown + "`)";
    }
    return detail::located_error(ErrorCode::parse, source_name, where.line, what);
  }
  const TableReader root(document, "", "", source_name);
  if (auto keys = root.check_keys({"rig", "humerus", "sensor", "joint", "devices"}); !keys) {
    return keys.error();
  }
  RigDescription rig;
  if (auto status = read_rig_table(root, rig); !status) {
    return status.error();
  }
  auto humerus = read_humerus(root);
  if (!humerus) {
    return humerus.error();
  }
  rig.q_thorax_humerus_zero = *humerus;
  if (auto status = read_sensor(root, rig); !status) {
    return status.error();
  }
  auto joints = read_joints(root);
  if (!joints) {
    return joints.error();
  }
  for (std::size_t i = 0; i < 3; ++i) {
    rig.joints[i] = std::move((*joints)[i].spec);
  }
  if (auto status = check_rig(rig); !status) {
    return Error{status.error().code, source_name + ": " + status.error().message};
  }
  return rig;
}

Result<RigDescription> load_rig_file(const std::string& path) {
  auto text = detail::read_text_file(path, detail::kMaxTomlFileBytes, "rig file");
  if (!text) {
    return text.error();
  }
  return parse_rig(*text, path);
}

std::string default_rig_path() {
  if (const char* env = std::getenv("SWINGSPIN_RIG"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        (exe.parent_path() / SWINGSPIN_DATA_FROM_BIN / "rigs" / kDefaultRigFile).lexically_normal();
    if (std::filesystem::is_regular_file(installed, ec)) {
      return installed.string();
    }
  }
  return (std::filesystem::path(SWINGSPIN_SOURCE_RIGS_DIR) / kDefaultRigFile).string();
}

}  // namespace swingspin::rigfile
