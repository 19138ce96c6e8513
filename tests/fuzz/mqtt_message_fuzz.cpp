// What another station publishes (swingspin/mqtt/remote_source.hpp): any
// bytes as a sample message and as a status message. A message parsed as a
// sample has a finite time and unit quaternions; a status a unit vertical
// and a rate in range; anything else is an error, never an exception.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "fuzz_input.hpp"
#include "swingspin/mqtt/remote_source.hpp"

namespace mqtt = swingspin::mqtt;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (auto s = mqtt::parse_remote_sample(text)) {
    FUZZ_CHECK(std::isfinite(s->sample.t_s), "a sample time that is not finite");
    FUZZ_CHECK(std::abs(s->sample.q_world_imu.quaternion().tensor() - 1.0) < 1e-9,
               "q_world_imu not unit");
    if (s->sample.q_world_thorax_imu) {
      FUZZ_CHECK(std::abs(s->sample.q_world_thorax_imu->quaternion().tensor() - 1.0) < 1e-9,
                 "q_world_thorax_imu not unit");
    }
    FUZZ_CHECK(std::isfinite(s->age_s) && s->age_s >= 0.0, "age_s");
    FUZZ_CHECK(!s->utc_s || (std::isfinite(*s->utc_s) && *s->utc_s >= 0.0), "utc before 1970");
    FUZZ_CHECK(!s->sample.sensor_calibration || *s->sample.sensor_calibration <= 3,
               "sensor_calibration above 3");
  } else {
    FUZZ_CHECK(!s.error().message.empty(), "an error without a message");
  }
  if (auto st = mqtt::parse_remote_status(text)) {
    FUZZ_CHECK(std::abs(st->up_world.norm() - 1.0) < 1e-9, "up_world not unit");
    FUZZ_CHECK(st->rate_hz >= 0.0 && st->rate_hz <= 100000.0, "rate_hz out of range");
    FUZZ_CHECK(st->source.size() <= 200, "source too long");
  }
  return 0;
}
