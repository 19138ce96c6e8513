// What the rig layer's tests share: the shipped rigs, polling a sample
// source through a readout pipeline, and reporting a measured figure.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/core/readout.hpp"
#include "swingspin/rig/simulated_source.hpp"
#include "swingspin/rig/source.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace swingspin::rig::test {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

inline std::string source_path(const std::string& relative) {
  return std::string(SWINGSPIN_SOURCE_DIR) + "/" + relative;
}

inline RigDescription load_rig(const std::string& relative) {
  auto rig = rigfile::load_rig_file(source_path(relative));
  EXPECT_TRUE(rig.has_value()) << rig.error().message;
  return rig ? *rig : RigDescription{};
}

inline RigDescription gimbal() {
  return load_rig("rigs/gimbal_yxy.toml");
}

/// A figure the test measured, printed and kept in the test's XML report.
inline void figure(const std::string& name, double value, const char* unit) {
  std::printf("[figure] %s = %.4g %s\n", name.c_str(), value, unit);
  ::testing::Test::RecordProperty(name, std::to_string(value));
}

struct Collected {
  std::vector<SourceSample> samples;
  std::vector<AnatomicalReadout> readouts;
};

/// Polls `source` for `seconds` of its time (or to the end of a replay),
/// running every sample through the pipeline; a paced source gets 2 ms
/// between polls.
inline Collected collect(SampleSource& source, ReadoutPipeline& pipeline, double seconds) {
  Collected c;
  const double t0 = source.status().now_s;
  std::vector<SourceSample> batch;
  while (source.status().now_s - t0 < seconds && !source.status().finished) {
    batch.clear();
    const Status st = source.poll(batch);
    EXPECT_TRUE(st.ok()) << (st ? "" : st.error().message);
    if (!st) {
      break;
    }
    for (const SourceSample& s : batch) {
      c.samples.push_back(s);
      c.readouts.push_back(pipeline.update({s.t_s, s.q_world_imu, s.q_world_thorax_imu}));
    }
    if (source.paced()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  return c;
}

/// The simulated rig moving through `motion` as fast as it goes.
inline SimSourceOptions unpaced(const std::string& motion) {
  SimSourceOptions o;
  o.motion = motion;
  o.pace = 0.0;
  return o;
}

inline std::unique_ptr<SampleSource> simulated(const RigDescription& rig,
                                               const SimSourceOptions& o) {
  auto s = open_simulated_source(rig, o);
  EXPECT_TRUE(s.has_value()) << s.error().message;
  return s ? std::move(s).value() : nullptr;
}

}  // namespace swingspin::rig::test
