// The browser view's server against hostile clients over real sockets:
// viewers that never read, connections that send nothing or trickle a
// request, floods of stream clients. Whatever they do, a new viewer's page
// loads at once. Each test sets the hostile load up and waits for the
// server to hold it (its own counters), then measures the new viewer;
// the bounds are deadlines for a failure, far above the figures printed
// (a loaded machine must never fail them), and the figures are printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "swingspin/web/assets.hpp"
#include "swingspin/web/web_view.hpp"
#include "web/raw_http.hpp"

// Last: httplib.h's <resolv.h> defines a `_res` macro that Eigen trips on.
#include <httplib.h>

namespace swingspin::web {
namespace {

using Clock = std::chrono::steady_clock;
using test::RawConnection;

double since_s(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool wait_for(const std::function<bool()>& done, double deadline_s) {
  const auto t0 = Clock::now();
  while (!done()) {
    if (since_s(t0) > deadline_s) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

std::unique_ptr<WebView> start_local(WebViewOptions options = {}) {
  options.port = 0;
  auto view = WebView::start(options);
  EXPECT_TRUE(view.has_value()) << (view ? "" : view.error().message);
  return view ? std::move(*view) : nullptr;
}

// A deadline far above what any answer takes (the figures printed are
// milliseconds), and below the stalls this guards against (10 s and more).
constexpr double kAnswerDeadline_s = 5.0;

// What a new viewer's browser does: the page, then every file it loads,
// over one keep-alive connection. Returns the time to the last byte.
struct PageLoad {
  bool ok = false;
  double page_s = 0.0;   ///< GET / answered in full
  double files_s = 0.0;  ///< and every embedded file after it
  std::string error;
};

PageLoad load_page(int port) {
  PageLoad load;
  httplib::Client client("127.0.0.1", port);
  client.set_connection_timeout(30);
  client.set_read_timeout(30);
  client.set_keep_alive(true);
  const auto t0 = Clock::now();
  auto page = client.Get("/");
  load.page_s = since_s(t0);
  if (!page || page->status != 200 ||
      page->body.find("<canvas id=\"scene\"") == std::string::npos) {
    load.error = page ? "GET / answered " + std::to_string(page->status)
                      : "GET / failed: " + httplib::to_string(page.error());
    return load;
  }
  for (const Asset& asset : embedded_assets()) {
    auto res = client.Get(std::string(asset.path));
    if (!res || res->status != 200 || res->body.size() != asset.bytes.size()) {
      load.error = "GET " + std::string(asset.path) + " failed";
      return load;
    }
  }
  load.files_s = since_s(t0);
  load.ok = true;
  return load;
}

// Connections that hold the server up: stream viewers that never read (a
// small receive buffer), connections that send nothing, and requests that
// trickle in a header line every half second and never end.
class HostileLoad {
 public:
  HostileLoad(int port, int stalled_viewers, int silent, int trickling) {
    for (int i = 0; i < stalled_viewers; ++i) {
      auto c = std::make_unique<RawConnection>(port, 4096);
      c->get("/events");
      held_.push_back(std::move(c));
    }
    for (int i = 0; i < silent; ++i) {
      held_.push_back(std::make_unique<RawConnection>(port));
    }
    for (int i = 0; i < trickling; ++i) {
      auto c = std::make_unique<RawConnection>(port);
      c->send_all("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n");
      trickling_.push_back(c.get());
      held_.push_back(std::move(c));
    }
    if (!trickling_.empty()) {
      trickler_ = std::thread([this] {
        for (int n = 0; run_; ++n) {
          for (RawConnection* c : trickling_) {
            c->send_all("X-Slow-" + std::to_string(n) + ": 1\r\n");
          }
          for (int i = 0; i < 50 && run_; ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
          }
        }
      });
    }
  }
  HostileLoad(const HostileLoad&) = delete;
  HostileLoad& operator=(const HostileLoad&) = delete;
  ~HostileLoad() {
    run_ = false;
    if (trickler_.joinable()) {
      trickler_.join();
    }
  }

 private:
  std::vector<std::unique_ptr<RawConnection>> held_;
  std::vector<RawConnection*> trickling_;
  std::atomic<bool> run_{true};
  std::thread trickler_;
};

TEST(WebViewHostile, PageLoadsAtOnceWhileStalledViewersAndHalfOpenConnectionsHoldOn) {
  auto view = start_local();
  ASSERT_TRUE(view);
  const std::size_t viewers = WebViewOptions{}.max_viewers;
  HostileLoad hostile(view->port(), static_cast<int>(viewers), 15, 15);
  // The server holds them all: every viewer slot is taken.
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == viewers; }, 30.0));
  view->publish({{"schema", 1}, {"t_s", 0.0}});
  const PageLoad load = load_page(view->port());
  std::printf(
      "with %zu stalled viewers, 15 silent and 15 trickling connections: GET / in %.1f ms, "
      "the page and its %zu files in %.1f ms\n",
      viewers, 1e3 * load.page_s, embedded_assets().size(), 1e3 * load.files_s);
  ASSERT_TRUE(load.ok) << load.error;
  EXPECT_LT(load.page_s, kAnswerDeadline_s);
  EXPECT_LT(load.files_s, 2 * kAnswerDeadline_s);
}

// Every connection answered at once: the status of each (0 when it was
// closed without one), and the time to the last answer.
struct Answers {
  int ok = 0;           ///< 200
  int busy = 0;         ///< 503
  int closed = 0;       ///< closed with no status line
  int unanswered = 0;   ///< nothing by the deadline
  double last_s = 0.0;  ///< the last status line or close
};

Answers read_heads(std::vector<std::unique_ptr<RawConnection>>& connections, Clock::time_point t0,
                   double deadline_s) {
  Answers a;
  for (auto& c : connections) {
    const double left_s = deadline_s - since_s(t0);
    const auto head = left_s > 0.0 ? c->read_head(left_s) : std::nullopt;
    if (head) {
      (head->status == 200 ? a.ok : head->status == 503 ? a.busy : a.closed) += 1;
      a.last_s = std::max(a.last_s, since_s(t0));
    } else if (since_s(t0) < deadline_s) {
      ++a.closed;
      a.last_s = std::max(a.last_s, since_s(t0));
    } else {
      ++a.unanswered;
    }
  }
  return a;
}

TEST(WebViewHostile, TwoHundredStreamClientsAreEachAnsweredAtOnce) {
  auto view = start_local();
  ASSERT_TRUE(view);
  const std::size_t viewers = WebViewOptions{}.max_viewers;
  constexpr int kClients = 200;
  std::vector<std::unique_ptr<RawConnection>> clients;
  const auto t0 = Clock::now();
  for (int i = 0; i < kClients; ++i) {
    auto c = std::make_unique<RawConnection>(view->port());
    ASSERT_TRUE(c->connected());
    c->get("/events");  // and never closes: a keep-alive client
    clients.push_back(std::move(c));
  }
  const Answers a = read_heads(clients, t0, kAnswerDeadline_s);
  std::printf(
      "%d stream clients at once: %d streams, %d answered 503, %d closed, %d unanswered after "
      "%.0f s; the last answer after %.1f ms\n",
      kClients, a.ok, a.busy, a.closed, a.unanswered, kAnswerDeadline_s, 1e3 * a.last_s);
  EXPECT_EQ(a.ok, static_cast<int>(viewers));
  EXPECT_EQ(a.busy, kClients - static_cast<int>(viewers));
  EXPECT_EQ(a.unanswered, 0);
  // And a new page still loads while the streams are open.
  const PageLoad load = load_page(view->port());
  std::printf("then GET / in %.1f ms\n", 1e3 * load.page_s);
  ASSERT_TRUE(load.ok) << load.error;
  EXPECT_LT(load.page_s, kAnswerDeadline_s);
}

// Reads until the server closes the connection; true if it did before the
// deadline (whatever it sent first is in `got`).
bool closed_by_server(RawConnection& c, double deadline_s, std::string* got = nullptr) {
  const auto t0 = Clock::now();
  while (since_s(t0) < deadline_s) {
    const auto bytes = c.read_some(0.05);
    if (!bytes) {
      return true;
    }
    if (got != nullptr) {
      *got += *bytes;
    }
  }
  return false;
}

TEST(WebViewHostile, ConnectionsThatSendNothingOrTrickleAreClosed) {
  auto view = start_local();
  ASSERT_TRUE(view);
  RawConnection silent(view->port());
  RawConnection trickling(view->port());
  ASSERT_TRUE(trickling.send_all("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
  ASSERT_TRUE(wait_for([&] { return view->stats().open_connections == 2; }, 30.0));
  std::atomic<bool> run{true};
  std::thread trickle([&] {
    for (int n = 0; run; ++n) {
      trickling.send_all("X-Slow-" + std::to_string(n) + ": 1\r\n");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  const auto t0 = Clock::now();
  // The idle limit (2 s) and the request limit (2 s from its first byte):
  // each is closed, and well before the deadline for this test.
  EXPECT_TRUE(closed_by_server(silent, 30.0));
  const double silent_s = since_s(t0);
  EXPECT_TRUE(closed_by_server(trickling, 30.0));
  const double trickling_s = since_s(t0);
  run = false;
  trickle.join();
  std::printf("a silent connection closed after %.2f s, a trickled request after %.2f s\n",
              silent_s, trickling_s);
  EXPECT_TRUE(wait_for([&] { return view->stats().open_connections == 0; }, 30.0));
  EXPECT_EQ(view->stats().timed_out_connections, 2U);
}

TEST(WebViewHostile, AnOverlongRequestIsCut) {
  auto view = start_local();
  ASSERT_TRUE(view);
  RawConnection c(view->port());
  std::string head = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  while (head.size() < 200 * 1024) {
    head += "X-Padding: " + std::string(1000, 'x') + "\r\n";
  }
  c.send_all(head);  // may fail part way: the server stops reading
  std::string got;
  EXPECT_TRUE(closed_by_server(c, 30.0, &got));
  EXPECT_EQ(got.find("HTTP/1.1 200"), std::string::npos) << got.substr(0, 200);
}

TEST(WebViewHostile, BeyondMaxConnectionsANewOneIsAnswered503AtOnce) {
  WebViewOptions options;
  options.max_connections = options.max_viewers + 8;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  {
    std::vector<std::unique_ptr<RawConnection>> held;
    for (std::size_t i = 0; i < options.max_connections; ++i) {
      held.push_back(std::make_unique<RawConnection>(view->port()));
    }
    ASSERT_TRUE(
        wait_for([&] { return view->stats().open_connections == options.max_connections; }, 30.0));
    RawConnection one_more(view->port());
    ASSERT_TRUE(one_more.get("/"));
    const auto t0 = Clock::now();
    const auto head = one_more.read_head(kAnswerDeadline_s);
    const double answered_s = since_s(t0);
    ASSERT_TRUE(head);
    std::printf("connection %zu of %zu: %d in %.1f ms\n", options.max_connections + 1,
                options.max_connections, head->status, 1e3 * answered_s);
    EXPECT_EQ(head->status, 503);
    EXPECT_EQ(head->headers.at("connection"), "close");
    EXPECT_EQ(head->headers.at("retry-after"), "1");
    EXPECT_TRUE(closed_by_server(one_more, 30.0));
    EXPECT_EQ(view->stats().refused_connections, 1U);
  }
  // The held connections are gone: pages load again.
  ASSERT_TRUE(wait_for([&] { return view->stats().open_connections == 0; }, 30.0));
  const PageLoad load = load_page(view->port());
  EXPECT_TRUE(load.ok) << load.error;
}

TEST(WebViewHostile, RefusalsCloseTheirConnection) {
  WebViewOptions options;
  options.max_viewers = 1;
  options.max_connections = 9;
  auto view = start_local(options);
  ASSERT_TRUE(view);
  test::EventStreamReader viewer(view->port());
  ASSERT_TRUE(wait_for([&] { return view->stats().viewers == 1; }, 30.0));
  const struct {
    const char* request;
    int status;
  } cases[] = {
      {"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 503},  // no viewer slot
      {"POST / HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1\r\n\r\nx", 405},
      {"GET / HTTP/1.1\r\nHost: attacker.example\r\n\r\n", 403},
      {"GET / HTTP/1.1\r\n\r\n", 400},  // no Host
      {"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nHost: attacker.example\r\n\r\n", 400},
  };
  for (const auto& c : cases) {
    RawConnection conn(view->port());
    // The request, and a second one behind it on the same connection: a
    // refusal must not answer it.
    ASSERT_TRUE(
        conn.send_all(std::string(c.request) + "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
    const auto head = conn.read_head(kAnswerDeadline_s);
    ASSERT_TRUE(head) << c.request;
    EXPECT_EQ(head->status, c.status) << c.request;
    EXPECT_EQ(head->headers.at("connection"), "close") << c.request;
    EXPECT_FALSE(head->headers.contains("keep-alive")) << c.request;
    EXPECT_EQ(head->connection_headers, 1) << c.request;
    std::string rest = conn.take_body_start();
    EXPECT_TRUE(closed_by_server(conn, 30.0, &rest)) << c.request;
    EXPECT_EQ(rest.find("HTTP/1.1"), std::string::npos) << c.request << rest;
  }
}

TEST(WebViewHostile, HostHeaderIsRequiredOfHttp11Only) {
  auto view = start_local();
  ASSERT_TRUE(view);
  RawConnection old_client(view->port());
  ASSERT_TRUE(old_client.send_all("GET / HTTP/1.0\r\n\r\n"));  // HTTP/1.0 had no Host
  const auto head = old_client.read_head(kAnswerDeadline_s);
  ASSERT_TRUE(head);
  EXPECT_EQ(head->status, 200);
}

TEST(WebViewHostile, AConnectionServesAtMostAHundredRequests) {
  auto view = start_local();
  ASSERT_TRUE(view);
  RawConnection c(view->port());
  std::string requests;
  for (int i = 0; i < 101; ++i) {
    requests += "HEAD /status HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  }
  ASSERT_TRUE(c.send_all(requests));
  std::string got;
  ASSERT_TRUE(closed_by_server(c, 30.0, &got));
  std::size_t answers = 0;
  for (std::size_t at = got.find("HTTP/1.1 200"); at != std::string::npos;
       at = got.find("HTTP/1.1 200", at + 1)) {
    ++answers;
  }
  EXPECT_EQ(answers, 100U);
  // The last answer says so.
  const std::size_t last = got.rfind("HTTP/1.1 200");
  ASSERT_NE(last, std::string::npos);
  EXPECT_NE(got.find("Connection: close", last), std::string::npos);
  EXPECT_NE(got.substr(0, last).find("Keep-Alive: timeout=2, max=100"), std::string::npos);
}

TEST(WebViewHostile, StopIsPromptWhateverTheClientsDo) {
  auto view = start_local();
  ASSERT_TRUE(view);
  HostileLoad hostile(view->port(), 4, 4, 4);
  test::EventStreamReader viewer(view->port());
  ASSERT_TRUE(wait_for([&] { return view->stats().open_connections == 13; }, 30.0));
  const auto t0 = Clock::now();
  view->stop();
  const double stop_s = since_s(t0);
  std::printf("stop with 13 connections open (stalled, silent, trickling, a viewer): %.1f ms\n",
              1e3 * stop_s);
  EXPECT_LT(stop_s, kAnswerDeadline_s);
  EXPECT_EQ(view->stats().open_connections, 0U);
}

}  // namespace
}  // namespace swingspin::web
