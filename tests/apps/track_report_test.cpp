// The tracking figures of `sim --track-report` (apps/swingspin
// track_report.hpp), against analytic references: a model that is the
// student delayed by a known time, and one offset by a known angle.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <nlohmann/json.hpp>

#include "track_report.hpp"

namespace swingspin::app {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// The student's arm: a swing about the lateral axis, sinusoidal.
Rotation student_at(double t_s) {
  return Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitZ(),
                                        (40.0 + 30.0 * std::sin(2.0 * t_s)) * kDeg);
}

std::vector<TrackPoseSample> record(double delay_s, double offset_deg, double driven_from_s,
                                    double driven_to_s) {
  std::vector<TrackPoseSample> out;
  // 100 Hz, with the samples' times jittered (as a sampling thread's are).
  for (int k = 0; k < 800; ++k) {
    TrackPoseSample s;
    s.t_s = 100.0 + k * 0.01 + ((k * 7) % 5) * 0.001;
    s.student = student_at(s.t_s);
    s.model = Rotation::from_unit_axis_angle(Eigen::Vector3d::UnitX(), offset_deg * kDeg) *
              student_at(s.t_s - delay_s);
    s.driven = s.t_s - 100.0 >= driven_from_s && s.t_s - 100.0 <= driven_to_s;
    out.push_back(s);
  }
  return out;
}

TEST(TrackReport, TheLagIsTheKnownDelayOfTheModel) {
  const auto f = track_figures(record(0.040, 0.0, 0.5, 7.0));
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->lag_s, 0.040, 0.0015);
  EXPECT_LT(f->rms_at_lag_deg, 0.05);
  // The rms error at the same instant: the path's speed times the delay,
  // |d angle / dt| = 60 cos(2 t) deg/s, its rms over whole periods
  // 60 / sqrt(2) (the window, 5.5 s, is close to 1.75 periods: 5 %).
  EXPECT_NEAR(f->rms_error_deg, 60.0 / std::sqrt(2.0) * 0.040, 0.1);
  // The window: from 1 s after the first driven sample to the last.
  EXPECT_NEAR(f->window_start_s, 1.5, 0.011);
  EXPECT_NEAR(f->window_end_s, 7.0, 0.011);
}

TEST(TrackReport, AnOffsetModelIsItsAngleAwayWithNoLag) {
  const auto f = track_figures(record(0.0, 3.0, 0.0, 8.0));
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(f->rms_error_deg, 3.0, 1e-6);
  EXPECT_NEAR(f->max_error_deg, 3.0, 1e-6);
  EXPECT_NEAR(f->lag_s, 0.0, 0.0015);
}

TEST(TrackReport, NothingDrivenOrTooShortGivesNoFigures) {
  EXPECT_FALSE(track_figures(record(0.0, 0.0, 100.0, 200.0)).has_value());
  EXPECT_FALSE(track_figures(record(0.0, 0.0, 1.0, 1.5)).has_value());
  EXPECT_FALSE(track_figures({}).has_value());
  const nlohmann::json j = nlohmann::json::parse(track_report_json(std::nullopt, 12));
  EXPECT_EQ(j["event"], "track_report");
  EXPECT_EQ(j["following"], false);
  EXPECT_EQ(j["samples_taken"], 12);
}

TEST(TrackReport, TheJsonCarriesTheFigures) {
  const auto f = track_figures(record(0.02, 1.0, 0.0, 8.0));
  ASSERT_TRUE(f.has_value());
  const nlohmann::json j = nlohmann::json::parse(track_report_json(f, 800));
  EXPECT_EQ(j["schema"], 1);
  EXPECT_EQ(j["following"], true);
  EXPECT_DOUBLE_EQ(j["rms_error_deg"].get<double>(), f->rms_error_deg);
  EXPECT_DOUBLE_EQ(j["lag_s"].get<double>(), f->lag_s);
  EXPECT_EQ(j["samples"].get<std::size_t>(), f->samples);
}

}  // namespace
}  // namespace swingspin::app
