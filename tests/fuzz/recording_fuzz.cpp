// Recordings (recording.hpp) from any text: an error names the source and
// a line; a recording that parses has unit quaternions (to 1e-6, as the
// reader allows, renormalised) and finite values everywhere, and its
// warnings name the source. What replay makes of it (recording_export.hpp:
// the checks, the OpenSense and OpenSim files, the SVG plot) is made from
// any recording that parses: warnings that name the source, files without
// a non-finite number, a plot that closes its root element.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "swingspin/readout_io/recording.hpp"
#include "swingspin/readout_io/recording_export.hpp"

namespace rio = swingspin::readout_io;

namespace {

void check_unit(const swingspin::Rotation& r, const char* what) {
  const auto q = r.wxyz();
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  FUZZ_CHECK(std::abs(norm - 1.0) < 1e-12, "%s of norm %.17g", what, norm);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.csv";
  auto rec = rio::parse_recording(text, source);
  if (!rec) {
    FUZZ_CHECK(rec.error().message.rfind(source + ":", 0) == 0, "message without its place: %s",
               rec.error().message.c_str());
    return 0;
  }
  for (const std::string& w : rec->warnings) {
    FUZZ_CHECK(w.rfind(source + ":", 0) == 0, "warning without its place: %s", w.c_str());
  }
  if (rec->header.mounting) {
    check_unit(rec->header.mounting->q_humerus_imu, "mounting");
  }
  for (const rio::RecordingRow& row : rec->rows) {
    FUZZ_CHECK(std::isfinite(row.t_s), "t_s %.17g", row.t_s);
    check_unit(row.q_world_imu, "q_world_imu");
    if (row.q_world_thorax_imu) {
      check_unit(*row.q_world_thorax_imu, "q_world_thorax_imu");
    }
    FUZZ_CHECK(rec->header.model_columns || !row.q_thorax_humerus_model,
               "a model's pose without the model's columns");
    if (row.q_thorax_humerus_model) {
      check_unit(*row.q_thorax_humerus_model, "q_thorax_humerus_model");
    }
    if (row.raw) {
      FUZZ_CHECK(row.raw->accel_mps2.allFinite() && row.raw->gyro_rad_s.allFinite(), "raw");
    }
    if (row.angles) {
      FUZZ_CHECK(std::isfinite(row.angles->spin_rad) && std::isfinite(row.angles->plane_rad),
                 "angles");
    }
  }
  swingspin::ReadoutPipeline pipeline;
  if (rec->header.mounting) {
    pipeline.set_mounting(*rec->header.mounting);
  }
  const auto readouts = rio::replay_readouts(*rec, pipeline);
  FUZZ_CHECK(readouts.size() == rec->rows.size(), "%zu readouts of %zu rows", readouts.size(),
             rec->rows.size());
  for (const std::string& w : rio::check_recording(*rec, readouts, source)) {
    FUZZ_CHECK(w.rfind(source + ":", 0) == 0, "check without its place: %s", w.c_str());
  }
  for (const std::string& out :
       {rio::opensense_orientations(*rec), rio::motion_file(readouts, source)}) {
    FUZZ_CHECK(out.find("nan") == std::string::npos && out.find("inf") == std::string::npos,
               "a non-finite number in an export");
  }
  // The header's source (any text: it may say "nan") is the subtitle.
  const std::string svg = rio::svg_plot(readouts, source, rec->header.source);
  FUZZ_CHECK(svg.size() >= 7 && svg.compare(svg.size() - 7, 7, "</svg>\n") == 0,
             "the plot does not end with </svg>");
  const std::string numbers = rio::svg_plot(readouts, source);
  FUZZ_CHECK(numbers.find("nan") == std::string::npos && numbers.find("inf") == std::string::npos,
             "a non-finite number in the plot");
  return 0;
}
