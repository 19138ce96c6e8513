// Rig files (rigfile.hpp, devices.hpp, rig_edit.hpp; the schema
// rigs/README.md) from any text (the whole input: the shipped rigs are the
// seeds): parse_rig either refuses it with a message that names the source,
// or gives a rig that check_rig accepts, whose values lie in the documented
// ranges; the [devices] section likewise. A rig that parses is edited as
// jog does (a joint and a zero picked from the input's size), and the edit
// is refused or parses to the new zero and direction, to the bit.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/rigfile/devices.hpp"
#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace rf = swingspin::rigfile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.toml";
  const std::size_t joint = size % 4;  // 3: no such joint
  auto rig = rf::parse_rig(text, source);
  if (!rig) {
    FUZZ_CHECK(rig.error().message.rfind(source, 0) == 0, "message without its source: %s",
               rig.error().message.c_str());
  } else {
    FUZZ_CHECK(swingspin::check_rig(*rig).ok(), "parsed a rig check_rig refuses");
    for (const auto& j : rig->joints) {
      const double speed_deg_s = j.max_speed_rad_s * 180.0 / 3.141592653589793;
      FUZZ_CHECK(speed_deg_s >= 0.1 - 1e-9 && speed_deg_s <= 3600.0 + 1e-9, "speed %.17g",
                 speed_deg_s);
      FUZZ_CHECK(j.min_rad < j.max_rad && std::isfinite(j.servo.zero_units), "joint %s",
                 j.name.c_str());
    }
    const std::size_t j = joint % 3;
    const double zero = rig->joints[j].servo.zero_units + static_cast<double>(size % 7) - 3.0 +
                        static_cast<double>(size % 13) / 13.0;
    const int direction =
        size % 5 == 0 ? -rig->joints[j].servo.direction : rig->joints[j].servo.direction;
    auto edited =
        rf::edit_servo_calibration(text, source, joint, rf::ServoCalibration{zero, direction});
    if (edited) {
      auto again = rf::parse_rig(*edited, source);
      FUZZ_CHECK(again.has_value(), "an accepted edit that does not parse");
      FUZZ_CHECK(joint < 3 && again->joints[joint].servo.zero_units == zero &&
                     again->joints[joint].servo.direction == direction,
                 "the edit of joint %zu did not land", joint + 1);
    }
    // jog's z: the new zero with the limit the servo no longer reaches
    // brought in (here: the max, a few degrees in).
    const double max_deg =
        rig->joints[j].max_rad * 180.0 / 3.141592653589793 - static_cast<double>(size % 11) / 2.0;
    auto narrowed =
        rf::edit_servo_calibration(text, source, joint, rf::ServoCalibration{zero, direction},
                                   rf::JointLimitsEdit{std::nullopt, max_deg});
    if (narrowed) {
      auto again = rf::parse_rig(*narrowed, source);
      FUZZ_CHECK(again.has_value(), "an accepted limits edit that does not parse");
      FUZZ_CHECK(joint < 3 && std::abs(again->joints[joint].max_rad * 180.0 / 3.141592653589793 -
                                       max_deg) < 1e-9,
                 "the limit edit of joint %zu did not land", joint + 1);
    }
  }
  auto devices = rf::parse_rig_devices(text, source);
  if (devices && devices->servos) {
    FUZZ_CHECK(devices->servos->baud >= 0, "baud %d", devices->servos->baud);
  }
  return 0;
}
