// Calibration files (calibration_file.hpp) from any text: an error names
// the source; a file that loads is written back (format_calibration) in a
// form that loads again to the same calibration (the pose name
// with a line break was written raw and no longer loaded).
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/readout_io/calibration_file.hpp"

namespace rio = swingspin::readout_io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.toml";
  auto cal = rio::parse_calibration(text, source);
  if (!cal) {
    FUZZ_CHECK(cal.error().message.rfind(source, 0) == 0, "message without its source: %s",
               cal.error().message.c_str());
    return 0;
  }
  const std::string written = rio::format_calibration(cal->calibration, cal->created_utc);
  auto again = rio::parse_calibration(written, "written.toml");
  FUZZ_CHECK(again.has_value(), "a calibration that loads is written as one that does not: %s",
             again ? "" : again.error().message.c_str());
  FUZZ_CHECK(again->calibration.pose_name == cal->calibration.pose_name &&
                 again->created_utc == cal->created_utc,
             "the text fields changed on the way");
  FUZZ_CHECK(
      again->calibration.t_start_s == cal->calibration.t_start_s &&
          again->calibration.quality.static_samples == cal->calibration.quality.static_samples &&
          again->calibration.mounting.q_humerus_imu.wxyz() ==
              cal->calibration.mounting.q_humerus_imu.wxyz(),
      "the numbers changed on the way");
  return 0;
}
