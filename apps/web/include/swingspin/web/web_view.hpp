// The browser view of the rig: a read-only HTTP server that serves the
// page (built into the program, assets.hpp) and streams samples (the
// readout sample of swingspin/json/sample_json.hpp, schema 2, or the
// mirror's report of swingspin/rig/mirror_loop.hpp, which the page tells
// by its fields) to every page that is open.
//
//   GET /         the page (index.html, or options.home_page), and its files
//                 and libraries
//   GET /events   text/event-stream: "retry: 1000", the latest sample at
//                 once, then one `data: {sample}` message per publish(), and
//                 every heartbeat period an `event: heartbeat` message
//                 (data {"t_s": seconds since start, "published": count})
//                 that tells the page the server is alive when no sample
//                 comes (a comment would be invisible to its script)
//   GET /status   {"viewers", "published", "dropped", "schema"}
//   HEAD          as GET, without the body
//   anything else 405 (Allow: GET, HEAD): nothing on the network changes
//                 anything, so nothing on the network can move a servo
//
// It listens on 127.0.0.1 unless told otherwise, and on another address
// only with allow_remote (listen_address.hpp). On the loopback interface
// it answers only requests whose Host names the loopback (DNS rebinding).
//
// No client can hold it up for the others (apps/web/src/http_connections.hpp):
// each connection gets a thread at once, up to max_connections (beyond
// them a connection is answered 503 at once and closed: nothing queues);
// a connection may wait 2 s for each request, a request must arrive within
// 2 s of its first byte (64 KiB at most), every write must make progress
// within 2 s and a response other than the event stream end within 30 s;
// a connection serves 100 requests at most; refusals (400, 403, 405, 503)
// close their connection. An HTTP/1.1 request without exactly one Host
// header is refused (400, RFC 9112 section 3.2).
//
// Threading: start() runs the server on its own threads (one listener,
// one per open connection; each open page's stream holds one).
// publish() may be called from any thread, concurrently with everything;
// it serialises the sample once, takes a lock only to hand the message to
// each viewer's bounded queue (event_stream.hpp), and never waits for a
// viewer: a slow viewer loses its oldest samples. It allocates and locks,
// so it is not for the control tick: call it from the producer's
// reporting code. stop() and the destructor return once every connection
// is closed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "swingspin/core/result.hpp"

namespace swingspin::web {

struct WebViewOptions {
  std::string address = "127.0.0.1";
  int port = 8765;  ///< 0: any free port (port() and url() say which)
  /// Needed to listen on anything but the loopback (0.0.0.0, a LAN address).
  bool allow_remote = false;
  /// Pages served at once; one more is answered 503 (the page retries).
  std::size_t max_viewers = 16;
  /// Samples held per viewer before its oldest are dropped.
  std::size_t queue_capacity = 256;
  /// Connections served at once, streams included; at least max_viewers
  /// + 8 (a page load opens a few). One more is answered 503 at once.
  std::size_t max_connections = 64;
  double heartbeat_period_s = 1.0;
  /// The page served at "/" (an embedded asset's path): the rig's view,
  /// or "/class.html" for `swingspin view`.
  std::string home_page = "/index.html";
};

struct WebViewStats {
  std::size_t viewers = 0;                  ///< pages connected to /events now
  std::uint64_t published = 0;              ///< publish() calls
  std::uint64_t dropped = 0;                ///< samples dropped for slow viewers, all viewers
  std::uint64_t connections = 0;            ///< /events connections accepted since start
  std::size_t open_connections = 0;         ///< HTTP connections being served now
  std::uint64_t refused_connections = 0;    ///< answered 503 at once: max_connections open
  std::uint64_t timed_out_connections = 0;  ///< closed for a time limit (idle, slow, stalled)
};

class WebView {
 public:
  /// Checks the options, binds and starts serving. Errors: out_of_range
  /// (a port outside [0, 65535], a non-loopback address without
  /// allow_remote, a zero queue or viewer count, max_connections below
  /// max_viewers + 8, a heartbeat period outside [0.05, 60] s), io (the address cannot be bound: in
  /// use, not this computer's).
  static Result<std::unique_ptr<WebView>> start(const WebViewOptions& options);

  WebView(const WebView&) = delete;
  WebView& operator=(const WebView&) = delete;
  WebView(WebView&&) = delete;
  WebView& operator=(WebView&&) = delete;
  ~WebView();

  /// Sends a sample to every connected page (and keeps it for pages that
  /// connect later). Thread-safe, non-blocking (see the top).
  void publish(const nlohmann::json& sample);
  /// Closes every connection and stops listening. Idempotent.
  void stop();

  [[nodiscard]] int port() const noexcept;
  [[nodiscard]] const std::string& address() const noexcept;
  /// What to open in a browser on this computer: "http://127.0.0.1:8765/".
  [[nodiscard]] std::string url() const;
  [[nodiscard]] WebViewStats stats() const;

 private:
  struct Impl;
  explicit WebView(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace swingspin::web
