// The browser view's server: where it listens, what it serves, and the
// event stream, checked over real sockets (a raw client written from the
// HTTP and event-stream specifications, raw_http.hpp; cpp-httplib's
// client for plain requests) against the files in the source tree.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numeric>
#include <sstream>
#include <thread>

#include "swingspin/web/assets.hpp"
#include "swingspin/web/web_view.hpp"
#include "web/raw_http.hpp"

// Last: httplib.h's <resolv.h> defines a `_res` macro that Eigen trips on.
#include <httplib.h>

namespace swingspin::web {
namespace {

using nlohmann::json;
using test::EventStreamReader;
using test::RawConnection;
using test::SseEvent;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kPage = std::string(SWINGSPIN_SOURCE_DIR) + "/apps/web/page";

std::unique_ptr<WebView> start_local(WebViewOptions options = {}) {
  options.port = 0;
  auto view = WebView::start(options);
  EXPECT_TRUE(view.has_value()) << (view ? "" : view.error().message);
  return view ? std::move(*view) : nullptr;
}

// The local address of every listening TCP socket on `port`, from the
// kernel's table (/proc/net/tcp, /proc/net/tcp6: address in hex, state
// 0A = LISTEN), independent of what the server says about itself.
std::vector<std::string> listening_addresses(int port) {
  std::vector<std::string> found;
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot;
      std::string local;
      std::string remote;
      std::string state;
      fields >> slot >> local >> remote >> state;
      const std::size_t colon = local.rfind(':');
      if (state == "0A" && std::stoi(local.substr(colon + 1), nullptr, 16) == port) {
        found.push_back(local.substr(0, colon));
      }
    }
  }
  return found;
}

bool wait_for(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

json sample(int n) {
  return {{"schema", 1}, {"n", n}, {"t_s", 0.01 * n}};
}

bool is_sample(const SseEvent& e) {
  return e.event.empty();
}

// --- where it listens ---------------------------------------------------

TEST(WebViewListen, ListensOnlyOnLoopbackByDefault) {
  const WebViewOptions defaults;
  EXPECT_EQ(defaults.address, "127.0.0.1");
  EXPECT_FALSE(defaults.allow_remote);
  auto view = start_local();
  ASSERT_TRUE(view);
  ASSERT_GT(view->port(), 0);
  EXPECT_EQ(view->address(), "127.0.0.1");
  EXPECT_EQ(view->url(), "http://127.0.0.1:" + std::to_string(view->port()) + "/");
  // 127.0.0.1 in /proc/net/tcp's byte order, and nothing else on the port.
  EXPECT_EQ(listening_addresses(view->port()), std::vector<std::string>{"0100007F"});
}

TEST(WebViewListen, RefusesEveryInterfaceWithoutTheAllowFlag) {
  for (const char* address : {"0.0.0.0", "::", ""}) {
    WebViewOptions options;
    options.address = address;
    options.port = 0;
    auto view = WebView::start(options);
    ASSERT_FALSE(view.has_value()) << "address '" << address << "'";
    EXPECT_EQ(view.error().code, ErrorCode::out_of_range);
    EXPECT_NE(view.error().message.find("refusing"), std::string::npos) << view.error().message;
    EXPECT_NE(view.error().message.find("--web-allow-remote"), std::string::npos)
        << view.error().message;
  }
  WebViewOptions lan;
  lan.address = "192.168.1.20";
  auto view = WebView::start(lan);
  ASSERT_FALSE(view.has_value());
  EXPECT_NE(view.error().message.find("'192.168.1.20'"), std::string::npos) << view.error().message;
}

TEST(WebViewListen, ServesEveryInterfaceOnlyWhenAllowed) {
  WebViewOptions options;
  options.address = "0.0.0.0";
  options.allow_remote = true;
  options.port = 0;
  auto view = WebView::start(options);
  ASSERT_TRUE(view.has_value()) << view.error().message;
  EXPECT_EQ(listening_addresses((*view)->port()), std::vector<std::string>{"00000000"});
  // What to open on this computer is still the loopback address.
  EXPECT_EQ((*view)->url(), "http://127.0.0.1:" + std::to_string((*view)->port()) + "/");
}

TEST(WebViewListen, RejectsPortsOutOfRangeAndBadSizes) {
  for (const int port : {-1, 65536, 100000}) {
    WebViewOptions options;
    options.port = port;
    auto view = WebView::start(options);
    ASSERT_FALSE(view.has_value()) << port;
    EXPECT_EQ(view.error().code, ErrorCode::out_of_range);
    EXPECT_NE(view.error().message.find(std::to_string(port)), std::string::npos);
  }
  WebViewOptions no_queue;
  no_queue.port = 0;
  no_queue.queue_capacity = 0;
  EXPECT_FALSE(WebView::start(no_queue).has_value());
  WebViewOptions fast_beat;
  fast_beat.port = 0;
  fast_beat.heartbeat_period_s = 0.0;
  EXPECT_FALSE(WebView::start(fast_beat).has_value());
  // No room for a page load beside the streams.
  WebViewOptions crowded;
  crowded.port = 0;
  crowded.max_connections = crowded.max_viewers + 7;
  auto refused = WebView::start(crowded);
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, ErrorCode::out_of_range);
  EXPECT_NE(refused.error().message.find("max_connections 23"), std::string::npos)
      << refused.error().message;
  crowded.max_connections = crowded.max_viewers + 8;
  EXPECT_TRUE(WebView::start(crowded).has_value());
}

TEST(WebViewListen, SaysWhenThePortIsTaken) {
  auto first = start_local();
  ASSERT_TRUE(first);
  WebViewOptions options;
  options.port = first->port();
  auto second = WebView::start(options);
  ASSERT_FALSE(second.has_value());
  EXPECT_EQ(second.error().code, ErrorCode::io);
  EXPECT_NE(second.error().message.find(std::to_string(first->port())), std::string::npos)
      << second.error().message;
}

// --- what it serves -----------------------------------------------------

TEST(WebViewPage, RootIsThePageFromTheSourceTree) {
  auto view = start_local();
  ASSERT_TRUE(view);
  httplib::Client client("127.0.0.1", view->port());
  auto res = client.Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(res->body, read_file(kPage + "/index.html"));
  EXPECT_NE(res->body.find("<canvas id=\"scene\""), std::string::npos);
  EXPECT_NE(res->get_header_value("Content-Security-Policy").find("default-src 'self'"),
            std::string::npos);
  EXPECT_EQ(res->get_header_value("X-Content-Type-Options"), "nosniff");
}

TEST(WebViewPage, ServesEachFileWithItsContentType) {
  auto view = start_local();
  ASSERT_TRUE(view);
  httplib::Client client("127.0.0.1", view->port());
  const std::string modules = kPage + "/node_modules";
  const struct {
    const char* path;
    std::string file;
    const char* type;
  } cases[] = {
      {"/app.js", kPage + "/app.js", "text/javascript; charset=utf-8"},
      {"/scene.js", kPage + "/scene.js", "text/javascript; charset=utf-8"},
      {"/stream.js", kPage + "/stream.js", "text/javascript; charset=utf-8"},
      {"/mirror.js", kPage + "/mirror.js", "text/javascript; charset=utf-8"},
      {"/style.css", kPage + "/style.css", "text/css; charset=utf-8"},
      {"/favicon.svg", kPage + "/favicon.svg", "image/svg+xml"},
      {"/vendor/three/three.module.js", modules + "/three/build/three.module.js",
       "text/javascript; charset=utf-8"},
      {"/vendor/three/three.core.js", modules + "/three/build/three.core.js",
       "text/javascript; charset=utf-8"},
      {"/vendor/three/addons/controls/OrbitControls.js",
       modules + "/three/examples/jsm/controls/OrbitControls.js", "text/javascript; charset=utf-8"},
      {"/vendor/uplot/uPlot.esm.js", modules + "/uplot/dist/uPlot.esm.js",
       "text/javascript; charset=utf-8"},
      {"/vendor/uplot/uPlot.min.css", modules + "/uplot/dist/uPlot.min.css",
       "text/css; charset=utf-8"},
  };
  for (const auto& c : cases) {
    // A browser asks for compression; the files go out as they are.
    auto res = client.Get(c.path, {{"Accept-Encoding", "gzip, deflate, br"}});
    ASSERT_TRUE(res) << c.path;
    EXPECT_EQ(res->status, 200) << c.path;
    EXPECT_EQ(res->get_header_value("Content-Type"), c.type) << c.path;
    EXPECT_FALSE(res->has_header("Content-Encoding")) << c.path;
    const std::string expected = read_file(c.file);
    ASSERT_FALSE(expected.empty()) << c.file;
    EXPECT_EQ(res->body.size(), expected.size()) << c.path;
    EXPECT_TRUE(res->body == expected) << c.path;
  }
}

TEST(WebViewPage, EveryEmbeddedFileIsServed) {
  auto view = start_local();
  ASSERT_TRUE(view);
  httplib::Client client("127.0.0.1", view->port());
  ASSERT_GE(embedded_assets().size(), 10U);
  for (const Asset& asset : embedded_assets()) {
    auto res = client.Head(std::string(asset.path));
    ASSERT_TRUE(res) << asset.path;
    EXPECT_EQ(res->status, 200) << asset.path;
    EXPECT_EQ(res->get_header_value("Content-Length"), std::to_string(asset.bytes.size()));
    EXPECT_TRUE(res->body.empty()) << asset.path;
  }
}

TEST(WebViewPage, UnknownPathIsNotFound) {
  auto view = start_local();
  ASSERT_TRUE(view);
  httplib::Client client("127.0.0.1", view->port());
  for (const char* path : {"/nope.js", "/vendor/", "/../CMakeLists.txt", "/index.html/x"}) {
    auto res = client.Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path;
  }
}

TEST(WebViewPage, RefusesEveryMethodButGetAndHead) {
  auto view = start_local();
  ASSERT_TRUE(view);
  httplib::Client client("127.0.0.1", view->port());
  std::vector<httplib::Result> results;
  results.push_back(client.Post("/", "x", "text/plain"));
  results.push_back(client.Post("/events", "{\"move\":1}", "application/json"));
  results.push_back(client.Put("/status", "x", "text/plain"));
  results.push_back(client.Patch("/index.html", "x", "text/plain"));
  results.push_back(client.Delete("/app.js"));
  results.push_back(client.Options("/events"));
  for (auto& res : results) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 405);
    EXPECT_EQ(res->get_header_value("Allow"), "GET, HEAD");
  }
  EXPECT_EQ(view->stats().published, 0U);
}

TEST(WebViewPage, AnswersOnlyRequestsAddressedToTheLoopback) {
  auto view = start_local();
  ASSERT_TRUE(view);
  const std::string port = std::to_string(view->port());
  for (const std::string& host :
       std::vector<std::string>{"127.0.0.1:" + port, "localhost:" + port, "[::1]:" + port}) {
    httplib::Client client("127.0.0.1", view->port());
    auto res = client.Get("/", {{"Host", host}});
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << host;
  }
  // A page elsewhere whose name was rebound to 127.0.0.1 (DNS rebinding).
  for (const std::string& host :
       std::vector<std::string>{"attacker.example:" + port, "127.0.0.1.attacker.example"}) {
    httplib::Client client("127.0.0.1", view->port());
    auto res = client.Get("/events", {{"Host", host}});
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 403) << host;
  }
}

TEST(WebViewPage, StatusCountsPublishedSamples) {
  auto view = start_local();
  ASSERT_TRUE(view);
  view->publish(sample(1));
  view->publish(sample(2));
  httplib::Client client("127.0.0.1", view->port());
  auto res = client.Get("/status");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  const json status = json::parse(res->body);
  EXPECT_EQ(status["published"], 2);
  EXPECT_EQ(status["viewers"], 0);
  EXPECT_EQ(status["schema"], 2);  // the sample's (docs/JSON.md)
}

// --- the event stream ---------------------------------------------------

TEST(WebViewEvents, StreamsPublishedSamplesInOrder) {
  auto view = start_local();
  ASSERT_TRUE(view);
  EventStreamReader reader(view->port());
  ASSERT_TRUE(reader.head());
  EXPECT_EQ(reader.head()->status, 200);
  EXPECT_EQ(reader.head()->headers.at("content-type"), "text/event-stream");
  EXPECT_EQ(reader.head()->headers.at("cache-control"), "no-store");
  EXPECT_FALSE(reader.head()->headers.contains("content-encoding"));
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  for (int n = 0; n < 50; ++n) {
    view->publish(sample(n));
  }
  const auto events = reader.read_until(50, is_sample, 30.0);
  std::vector<int> seen;
  for (const SseEvent& e : events) {
    if (is_sample(e)) {
      const json j = json::parse(e.data);
      EXPECT_EQ(j, sample(j["n"].get<int>()));
      seen.push_back(j["n"].get<int>());
    }
  }
  std::vector<int> expected(50);
  std::iota(expected.begin(), expected.end(), 0);
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(reader.parser().retry_ms(), 1000);
}

TEST(WebViewEvents, NewViewerGetsTheLatestSampleAtOnce) {
  auto view = start_local();
  ASSERT_TRUE(view);
  view->publish(sample(1));
  view->publish(sample(2));
  EventStreamReader reader(view->port());
  const auto events = reader.read_until(1, is_sample, 30.0);
  ASSERT_FALSE(events.empty());
  std::vector<json> samples;
  for (const SseEvent& e : events) {
    if (is_sample(e)) {
      samples.push_back(json::parse(e.data));
    }
  }
  ASSERT_EQ(samples.size(), 1U);
  EXPECT_EQ(samples[0]["n"], 2);
}

TEST(WebViewEvents, HeartbeatEverySecondWhenNoSampleComes) {
  auto view = start_local();  // the default period: 1 s
  ASSERT_TRUE(view);
  const auto t0 = std::chrono::steady_clock::now();
  EventStreamReader reader(view->port());
  auto is_beat = [](const SseEvent& e) { return e.event == "heartbeat"; };
  const auto events = reader.read_until(2, is_beat, 30.0);
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<json> beats;
  for (const SseEvent& e : events) {
    if (is_beat(e)) {
      beats.push_back(json::parse(e.data));
    }
  }
  ASSERT_EQ(beats.size(), 2U);
  std::printf("two heartbeats %.3f s after connecting, %.3f s apart\n", waited_s,
              beats[1]["t_s"].get<double>() - beats[0]["t_s"].get<double>());
  // The beats are due one and two periods after the stream began, which
  // was after t0 and after the view started: never sooner than 2 s. How
  // much later a loaded machine delivers them is not the server's doing, so
  // no upper bound on the wall clock here (read_until's 30 s is a hang
  // guard). The server's own stamps (seconds since the view started, taken
  // as each beat goes out) say each beat came no sooner than it was due.
  // Their difference may be a little under a period: the beats keep a grid,
  // and the first may go out late while the second is on time.
  EXPECT_GE(waited_s, 2.0 - 0.01);
  EXPECT_GE(beats[0]["t_s"].get<double>(), 1.0 - 0.01);
  EXPECT_GE(beats[1]["t_s"].get<double>(), 2.0 - 0.01);
  EXPECT_EQ(beats[1]["published"], 0);
}

TEST(WebViewEvents, HeartbeatsKeepTheirPeriodWhileSamplesFlow) {
  WebViewOptions options;
  options.heartbeat_period_s = 0.2;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  EventStreamReader reader(view->port());
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  std::atomic<bool> run{true};
  std::thread producer([&] {
    for (int n = 0; run; ++n) {
      view->publish(sample(n));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  auto is_beat = [](const SseEvent& e) { return e.event == "heartbeat"; };
  const auto events = reader.read_until(5, is_beat, 30.0);
  run = false;
  producer.join();
  const auto beats = std::count_if(events.begin(), events.end(), is_beat);
  EXPECT_EQ(beats, 5);
  // Samples kept flowing all the while: some before the first heartbeat
  // and after the last but one (a beat is due every 0.2 s; samples come
  // every 2 ms).
  const auto first_beat = std::find_if(events.begin(), events.end(), is_beat);
  const auto last_beat = std::find_if(events.rbegin(), events.rend(), is_beat).base() - 1;
  EXPECT_GT(std::count_if(events.begin(), first_beat, is_sample), 0);
  EXPECT_GT(std::count_if(first_beat, last_beat, is_sample), 0);
}

TEST(WebViewEvents, StalledViewerNeverHoldsUpPublishOrOtherViewers) {
  WebViewOptions options;
  options.queue_capacity = 64;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  // A viewer that asks for the stream and never reads, with a small
  // receive buffer so the kernel's buffers fill quickly.
  RawConnection stalled(view->port(), 4096);
  ASSERT_TRUE(stalled.get("/events"));
  EventStreamReader healthy(view->port());
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 2; }, 30.0));

  // 4000 samples of 4 kB: 16 MB, far beyond what the stalled socket holds.
  json big = sample(0);
  big["padding"] = std::string(4000, 'x');
  double worst_s = 0.0;
  constexpr int kSamples = 4000;
  // The healthy viewer reads all the while, on its own thread, as a browser
  // does, until it has the last sample (120 s is a hang guard). Read only
  // after the publishing, its socket too would fill, and a slow machine
  // (a sanitizer build under load took 3.3 s to publish) would have the
  // server give up on it as on any viewer that stops reading.
  auto is_last = [](const SseEvent& e) {
    return e.event.empty() && json::parse(e.data)["n"] == kSamples - 1;
  };
  std::vector<SseEvent> events;
  std::thread reading([&] { events = healthy.read_until(1, is_last, 120.0); });
  const auto t0 = std::chrono::steady_clock::now();
  for (int n = 0; n < kSamples; ++n) {
    big["n"] = n;
    const auto a = std::chrono::steady_clock::now();
    view->publish(big);
    worst_s = std::max(worst_s,
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  const double total_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Each publish serialises 4 kB and queues it: well under a millisecond
  // typically (printed; a loaded machine can deschedule any one of them
  // for seconds, so no single publish is timed against a bound). A publish
  // that waited for the stalled viewer would wait its write timeout (2 s)
  // each time its socket was full: 4000 of them would take hours, where
  // the guard below allows a minute. That it did not wait is shown by the
  // counts below: the stalled viewer's queue overflowed and dropped.
  std::printf("publish with a stalled viewer: %d samples of 4 kB in %.3f s, worst %.3f ms\n",
              kSamples, total_s, 1e3 * worst_s);
  EXPECT_LT(total_s, 60.0);

  // The healthy viewer gets the last sample (older ones may be dropped for
  // it too if it fell behind, but never the newest).
  reading.join();
  EXPECT_EQ(std::count_if(events.begin(), events.end(), is_last), 1);
  // The stalled viewer's queue overflowed: its oldest samples were dropped.
  EXPECT_GT(view->stats().dropped, static_cast<std::uint64_t>(kSamples / 2));
}

TEST(WebViewEvents, ViewerThatStopsReadingIsDisconnected) {
  auto view = start_local();
  ASSERT_TRUE(view);
  RawConnection stalled(view->port(), 4096);
  ASSERT_TRUE(stalled.get("/events"));
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  json big = sample(0);
  big["padding"] = std::string(4000, 'x');
  // Keep publishing until the server gives up on the viewer (its write
  // timeout is 2 s once the socket is full).
  const auto t0 = std::chrono::steady_clock::now();
  const bool dropped = wait_for(
      [&] {
        for (int i = 0; i < 20; ++i) {
          view->publish(big);
        }
        return view->stats().viewers == 0;
      },
      30.0);
  std::printf("a viewer that stopped reading dropped after %.2f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_TRUE(dropped);
}

TEST(WebViewEvents, RefusesMoreViewersThanConfigured) {
  WebViewOptions options;
  options.max_viewers = 1;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  EventStreamReader first(view->port());
  ASSERT_TRUE(first.head());
  EXPECT_EQ(first.head()->status, 200);
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  httplib::Client client("127.0.0.1", view->port());
  auto res = client.Get("/events");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 503);
  // Static files are still served while the stream slot is taken.
  auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
}

TEST(WebViewEvents, ViewerSlotIsFreedWhenThePageCloses) {
  auto view = start_local();
  ASSERT_TRUE(view);
  {
    EventStreamReader reader(view->port());
    ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  }
  // The server notices at its next write (a sample or the heartbeat).
  view->publish(sample(1));
  EXPECT_TRUE(wait_for([&] { return view->stats().viewers == 0; }, 30.0));
  EXPECT_EQ(view->stats().connections, 1U);
}

// --- lifecycle ----------------------------------------------------------

TEST(WebViewLifecycle, StopEndsOpenStreamsPromptly) {
  // A heartbeat far away: a stop that waited for the stream's next write
  // would take a minute; one that wakes the stream takes a scheduler's
  // wake-up. The bound sits between the two, far from both.
  WebViewOptions options;
  options.heartbeat_period_s = 60.0;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  EventStreamReader reader(view->port());
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  const int port = view->port();
  const auto t0 = std::chrono::steady_clock::now();
  view->stop();
  const double stop_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(stop_s, 30.0);
  reader.read_until(
      1, [](const SseEvent&) { return false; }, 30.0);
  EXPECT_TRUE(reader.ended());
  view->publish(sample(1));  // after stop: ignored, no crash
  view->stop();              // idempotent
  EXPECT_TRUE(listening_addresses(port).empty());
}

TEST(WebViewLifecycle, PublishFromManyThreadsWhileViewersComeAndGo) {
  auto view = start_local();
  ASSERT_TRUE(view);
  std::atomic<bool> run{true};
  std::vector<std::thread> producers;
  for (int p = 0; p < 3; ++p) {
    producers.emplace_back([&, p] {
      for (int n = 0; run; ++n) {
        view->publish(sample(p * 1000000 + n));
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  for (int i = 0; i < 5; ++i) {
    EventStreamReader reader(view->port());
    const auto events = reader.read_until(10, is_sample, 30.0);
    EXPECT_GE(std::count_if(events.begin(), events.end(), is_sample), 10);
  }
  run = false;
  for (auto& t : producers) {
    t.join();
  }
  view->stop();
  EXPECT_EQ(view->stats().viewers, 0U);
}

}  // namespace
}  // namespace swingspin::web
