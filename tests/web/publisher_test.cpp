// The browser view's publisher (swingspin/web/publisher.hpp): samples paced
// to the page, the newest kept, the last repeated and marked stale while
// the producer's sensor is stale; read back by a page over real sockets.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <nlohmann/json.hpp>

#include "raw_http.hpp"
#include "swingspin/core/readout.hpp"
#include "swingspin/json/sample_json.hpp"
#include "swingspin/web/publisher.hpp"
#include "swingspin/web/web_view.hpp"

namespace swingspin::web {
namespace {

// A clock the test sets: pacing is checked at chosen instants, not by sleeping.
class SetClock final : public Clock {
 public:
  [[nodiscard]] double now_s() const noexcept override { return t_s; }
  void sleep_until(double until_s) noexcept override { t_s = std::max(t_s, until_s); }
  double t_s = 100.0;
};

// --- the browser view's publisher ---------------------------------------------------

TEST(WebPublisher, PacesSamplesKeepsTheNewestAndRepeatsTheLastMarkedStale) {
  WebViewOptions wo;
  wo.port = 0;
  auto view = WebView::start(wo);
  ASSERT_TRUE(view) << view.error().message;
  test::EventStreamReader page((*view)->port());
  ASSERT_TRUE(page.head().has_value());
  SetClock clock;
  WebPublisher publisher(view->get(), /*max_hz=*/2.0, &clock);
  ASSERT_TRUE(publisher.active());
  const AnatomicalReadout a =
      anatomical_readout(*Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.5));
  json::SampleInfo info;
  info.source_description = "test";
  auto sample = [&](double t_s) { return json::sample_json(t_s, a, info); };
  publisher.offer(sample(0.00));
  clock.t_s += 0.01;
  publisher.offer(sample(0.01));  // within 1/2 s of the first: held back
  clock.t_s += 0.01;
  publisher.offer(sample(0.02));  // replaces it
  EXPECT_EQ((*view)->stats().published, 1U);
  clock.t_s += 0.47;      // 0.49 s after the first
  publisher.idle(false);  // not due yet
  EXPECT_EQ((*view)->stats().published, 1U);
  clock.t_s += 0.02;      // 0.51 s
  publisher.idle(false);  // due: the held-back newest goes out
  EXPECT_EQ((*view)->stats().published, 2U);
  publisher.idle(false);  // nothing pending, not stale: nothing
  EXPECT_EQ((*view)->stats().published, 2U);
  clock.t_s += 0.49;
  publisher.idle(true);  // stale, but the last went out 0.49 s ago
  EXPECT_EQ((*view)->stats().published, 2U);
  clock.t_s += 0.02;
  publisher.idle(true);  // stale: the last again, 0.51 s after it went out
  EXPECT_EQ((*view)->stats().published, 3U);
  clock.t_s += 0.3;
  publisher.offer(sample(1.0));   // under 1/2 s after the stale repeat: held back
  publisher.offer(sample(1.01));  // replaces it
  publisher.flush();              // the held-back newest, at the end
  EXPECT_EQ((*view)->stats().published, 4U);

  // What the page got: the four samples in order, the third marked stale.
  std::vector<nlohmann::json> samples;
  for (const test::SseEvent& e : page.read_until(
           4, [](const test::SseEvent& ev) { return ev.event.empty(); }, 30.0)) {
    if (e.event.empty()) {
      samples.push_back(nlohmann::json::parse(e.data));
    }
  }
  ASSERT_EQ(samples.size(), 4U);
  const std::vector<double> t = {0.00, 0.02, 0.02, 1.01};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(samples[i]["t_s"].get<double>(), t[i]) << i;
    EXPECT_EQ(samples[i]["stale"].get<bool>(), i == 2) << i;
    EXPECT_EQ(samples[i]["source_description"], "test");
    EXPECT_EQ(samples[i]["schema"], 2);
  }
}

TEST(WebPublisher, WithoutAViewItDoesNothing) {
  WebPublisher publisher(nullptr);
  EXPECT_FALSE(publisher.active());
  publisher.offer(json::sample_json(0.0, anatomical_readout(Rotation::identity()), {}));
  publisher.idle(true);
  publisher.flush();
}

}  // namespace
}  // namespace swingspin::web
