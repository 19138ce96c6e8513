// What another station publishes, parsed for `readout --from`
// (swingspin/mqtt/remote_source.hpp): the fields the readout needs, and
// messages that are not samples refused with the field named.
#include <gtest/gtest.h>

#include <cmath>

#include "swingspin/mqtt/remote_source.hpp"

namespace swingspin::mqtt {
namespace {

TEST(RemoteSample, TheSensorsOrientationsAndItsState) {
  // 45 deg about Y: w = cos(22.5 deg), y = sin(22.5 deg).
  const double c = std::cos(M_PI / 8);
  const double s = std::sin(M_PI / 8);
  auto r = parse_remote_sample(
      R"({"schema":2,"t_s":1.25,"stale":true,"age_s":0.004,"sensor_calibration":3,)"
      R"("q_world_imu":[)" +
      std::to_string(c) + ",0," + std::to_string(s) +
      R"(,0],"q_world_thorax_imu":[1,0,0,0],"isb":{}})");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->sample.t_s, 1.25);
  EXPECT_TRUE(r->stale);
  EXPECT_TRUE(r->sample.stale);
  EXPECT_EQ(r->age_s, 0.004);
  EXPECT_EQ(r->sample.sensor_calibration, 3);
  // The rotation turns X onto (cos 45, 0, -sin 45): about +Y.
  const Eigen::Vector3d x = r->sample.q_world_imu.apply(Eigen::Vector3d::UnitX());
  EXPECT_NEAR(x.x(), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(x.z(), -std::sqrt(0.5), 1e-6);
  ASSERT_TRUE(r->sample.q_world_thorax_imu);
}

TEST(RemoteSample, WhatIsNotASampleIsRefusedWithTheField) {
  struct Case {
    const char* payload;
    const char* says;
  };
  for (const Case& c :
       {Case{"", "not a JSON object"}, Case{"[1,2]", "not a JSON object"},
        Case{R"({"q_world_imu":[1,0,0,0]})", "t_s"},
        Case{R"({"t_s":"1","q_world_imu":[1,0,0,0]})", "t_s"}, Case{R"({"t_s":1})", "q_world_imu"},
        Case{R"({"t_s":1,"q_world_imu":[1,0,0]})", "q_world_imu"},
        Case{R"({"t_s":1,"q_world_imu":[0,0,0,0]})", "q_world_imu"},
        Case{R"({"t_s":1,"q_world_imu":[1,0,"0",0]})", "q_world_imu[2]"},
        Case{R"({"t_s":1,"q_world_imu":[1,0,0,0],"stale":1})", "stale"},
        Case{R"({"t_s":1,"q_world_imu":[1,0,0,0],"sensor_calibration":4})",
             "sensor_calibration"}}) {
    auto r = parse_remote_sample(c.payload);
    ASSERT_FALSE(r) << c.payload;
    EXPECT_EQ(r.error().code, ErrorCode::parse);
    EXPECT_NE(r.error().message.find(c.says), std::string::npos) << r.error().message;
  }
  EXPECT_FALSE(parse_remote_sample(std::string(70000, ' ')));
}

TEST(RemoteStatus, OnlineOfflineTheVerticalAndTheRate) {
  auto on = parse_remote_status(
      R"({"state":"online","up_world":[0,1,0],"thorax_sensor":true,"rate_hz":100,"source":"sim"})");
  ASSERT_TRUE(on) << on.error().message;
  EXPECT_TRUE(on->online);
  EXPECT_EQ(on->up_world, Eigen::Vector3d::UnitY());
  EXPECT_TRUE(on->thorax_sensor);
  EXPECT_EQ(on->rate_hz, 100.0);
  EXPECT_EQ(on->source, "sim");
  auto off = parse_remote_status(R"({"state":"offline"})");
  ASSERT_TRUE(off);
  EXPECT_FALSE(off->online);
  EXPECT_EQ(off->up_world, Eigen::Vector3d::UnitZ());
  for (const char* bad : {R"({"state":"maybe"})", R"({"state":"online","up_world":[0,2,0]})",
                          R"({"state":"online","rate_hz":-1})", R"({})"}) {
    EXPECT_FALSE(parse_remote_status(bad)) << bad;
  }
}

TEST(RemoteSample, TheStationsUtcTimeIsReadForTheTransit) {
  // Seconds since 1970 worked out by hand: 2000-01-01 is 10957 days after
  // 1970-01-01 (30 years, 7 of them leap), 946684800 s; 1 March 2000 is 60
  // days later (2000 is a leap year): 951868800 s.
  EXPECT_EQ(parse_utc("1970-01-01T00:00:00Z"), 0.0);
  EXPECT_EQ(parse_utc("2000-01-01T00:00:00.000Z"), 946684800.0);
  ASSERT_TRUE(parse_utc("2000-03-01T00:00:01.250Z"));
  EXPECT_DOUBLE_EQ(*parse_utc("2000-03-01T00:00:01.250Z"), 951868801.25);
  // Malformed or impossible dates are no time at all.
  for (const char* bad : {"", "2000-03-01 00:00:01Z", "2000-03-01T00:00:01", "2000-02-30T00:00:00Z",
                          "2000-13-01T00:00:00Z", "2000-03-01T24:00:00Z", "2000-03-01T00:00:0xZ",
                          "2000-03-01T00:00:01.25Z", "1969-12-31T23:59:59Z"}) {
    EXPECT_FALSE(parse_utc(bad)) << bad;
  }
  auto r =
      parse_remote_sample(R"({"t_s":1,"q_world_imu":[1,0,0,0],"utc":"2000-01-01T00:00:00.500Z"})");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->utc_s, 946684800.5);
  auto bad = parse_remote_sample(R"({"t_s":1,"q_world_imu":[1,0,0,0],"utc":12})");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("utc"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::mqtt
