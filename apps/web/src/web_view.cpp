#include "swingspin/web/web_view.hpp"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <mutex>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "swingspin/json/sample_json.hpp"
#include "swingspin/web/assets.hpp"
#include "swingspin/web/event_stream.hpp"
#include "swingspin/web/listen_address.hpp"

// After Eigen (through sample_json.hpp): httplib.h brings in <resolv.h>,
// whose `_res` macro breaks Eigen's parameters of that name.
#include <httplib.h>

#include "http_connections.hpp"

namespace swingspin::web {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr std::chrono::milliseconds kReconnectDelay{1000};
// Connections beyond the open pages' streams: a page load fetches its
// files over a few keep-alive connections at once (a browser opens up to 6).
constexpr std::size_t kMinSpareConnections = 8;
// An event stream's kernel send buffer: a page that stops reading fills it
// (and the client's receive window) within seconds at 60 samples a second,
// and is dropped the write timeout after.
constexpr int kStreamSendBuffer = 32 * 1024;
constexpr std::string_view kText = "text/plain; charset=utf-8";
// Everything the page loads comes from this server (it works offline, and
// a stray external URL shows up as a blocked load in the browser test).
// Inline script is allowed for the import map, which cannot be external.
constexpr const char* kContentSecurityPolicy =
    "default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data: blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'";

struct Viewer {
  explicit Viewer(std::size_t capacity) : queue(capacity) {}
  MessageQueue queue;
};

// Per /events response: what the content provider has sent so far.
struct StreamState {
  bool started = false;
  Clock::time_point next_beat;
  std::vector<MessageQueue::Message> batch;
  std::string out;
};

void common_headers(httplib::Response& res) {
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("Cross-Origin-Resource-Policy", "same-origin");
}

void text_response(httplib::Response& res, int status, const std::string& text) {
  res.status = status;
  common_headers(res);
  res.set_content(text + "\n", std::string(kText));
}

// A refusal ends the connection: the client gets no second try on it, and
// the connection's thread is free at once.
void refusal(httplib::Response& res, int status, const std::string& text) {
  text_response(res, status, text);
  res.set_header("Connection", "close");
}

detail::ConnectionLimits connection_limits(const WebViewOptions& options) {
  detail::ConnectionLimits limits;
  limits.max_connections = options.max_connections;
  return limits;
}

}  // namespace

struct WebView::Impl {
  WebViewOptions options;
  ListenAddress where;
  int port = 0;
  Clock::time_point started = Clock::now();
  Clock::duration heartbeat_period{};
  std::unique_ptr<detail::HttpConnections> server;
  std::thread listener;

  mutable std::mutex mutex;  // viewers, latest, stopping and the counters
  std::vector<std::shared_ptr<Viewer>> viewers;
  MessageQueue::Message latest;
  bool stopping = false;
  std::uint64_t published = 0;
  std::uint64_t dropped_by_gone_viewers = 0;
  std::uint64_t connections = 0;

  std::mutex stop_mutex;  // one stop() at a time
  bool stopped = false;

  void configure();
  void serve_asset(const httplib::Request& req, httplib::Response& res) const;
  void serve_events(httplib::Response& res);
  void serve_status(httplib::Response& res) const;
  bool write_events(StreamState& state, Viewer& viewer, httplib::DataSink& sink) const;
  void remove_viewer(const std::shared_ptr<Viewer>& viewer);
  [[nodiscard]] std::string heartbeat() const;
  [[nodiscard]] WebViewStats stats() const;
  void stop();
};

void WebView::Impl::configure() {
  server = std::make_unique<detail::HttpConnections>(connection_limits(options));
  httplib::Server& http = *server;
  http.set_tcp_nodelay(true);  // a sample is a small write: send it now
  // SO_REUSEADDR only (a restart may bind while old connections linger in
  // TIME_WAIT). cpp-httplib's default adds SO_REUSEPORT, with which a
  // second program would share the port silently instead of failing.
  http.set_socket_options([](socket_t sock) {
    const int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  // The socket timeouts cpp-httplib sets on each connection, behind the
  // deadlines of http_connections.hpp (which never block on the socket).
  http.set_read_timeout(2);
  http.set_write_timeout(2);
  http.set_payload_max_length(4096);

  http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (req.method != "GET" && req.method != "HEAD") {
      refusal(res, 405, "the swingspin browser view is read-only: it answers GET and HEAD only");
      res.set_header("Allow", "GET, HEAD");  // any request body is left unread
      return httplib::Server::HandlerResponse::Handled;
    }
    // RFC 9112 section 3.2: an HTTP/1.1 request has exactly one Host (a
    // 400 otherwise); without one it could not be told from a page
    // elsewhere whose name was rebound to this computer.
    const std::size_t hosts = req.get_header_value_count("Host");
    if (hosts > 1 || (hosts == 0 && req.version != "HTTP/1.0")) {
      refusal(res, 400,
              "the swingspin browser view answers requests with one Host header, such as " +
                  local_url(where.address, port) + " sends");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (where.loopback && !is_loopback_host_header(req.get_header_value("Host"))) {
      refusal(res, 403,
              "the swingspin browser view on this computer answers only to " +
                  local_url(where.address, port));
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // Every error answer closes its connection (a request cpp-httplib could
  // not read leaves the rest of the connection unreadable too); a
  // response that closes says only that (no Keep-Alive beside it), and
  // the connection ends once it is written.
  http.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    bool close = res.status >= 400;
    const auto [first, last] = res.headers.equal_range("Connection");
    for (auto it = first; it != last; ++it) {
      close = close || it->second == "close";
    }
    if (!close) {
      return;
    }
    // One "Connection: close" (the handler's and cpp-httplib's would be two).
    res.headers.erase("Connection");
    res.headers.erase("Keep-Alive");
    res.set_header("Connection", "close");
    if (detail::ConnectionStream* connection = detail::HttpConnections::current()) {
      connection->close_after_response();
    }
  });
  http.Get("/events",
           [this](const httplib::Request&, httplib::Response& res) { serve_events(res); });
  http.Get("/status",
           [this](const httplib::Request&, httplib::Response& res) { serve_status(res); });
  http.Get("/.*",
           [this](const httplib::Request& req, httplib::Response& res) { serve_asset(req, res); });
}

void WebView::Impl::serve_asset(const httplib::Request& req, httplib::Response& res) const {
  const Asset* asset = find_asset(req.path == "/" ? options.home_page : req.path);
  if (asset == nullptr) {
    text_response(res, 404, "not found: " + req.path);
    return;
  }
  common_headers(res);
  res.set_header("Cache-Control", "no-cache");
  if (asset->content_type.starts_with("text/html")) {
    res.set_header("Content-Security-Policy", kContentSecurityPolicy);
  }
  // A provider with a known length: the bytes go out straight from the
  // embedded array (no copy; cpp-httplib does not compress such bodies).
  const std::span<const unsigned char> bytes = asset->bytes;
  res.set_content_provider(
      bytes.size(), std::string(asset->content_type),
      [bytes](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        const auto* data = reinterpret_cast<const char*>(bytes.data());
        return sink.write(data + offset, length);
      });
}

void WebView::Impl::serve_status(httplib::Response& res) const {
  const WebViewStats s = stats();
  const json j = {{"viewers", s.viewers},
                  {"published", s.published},
                  {"dropped", s.dropped},
                  {"connections", s.connections},
                  {"schema", swingspin::json::kSchema}};
  common_headers(res);
  res.set_header("Cache-Control", "no-store");
  res.set_content(j.dump() + "\n", "application/json");
}

void WebView::Impl::serve_events(httplib::Response& res) {
  auto viewer = std::make_shared<Viewer>(options.queue_capacity);
  {
    const std::lock_guard lock(mutex);
    if (stopping) {
      refusal(res, 503, "the swingspin browser view is shutting down");
      return;
    }
    if (viewers.size() >= options.max_viewers) {
      refusal(res, 503,
              "too many pages are showing the swingspin browser view (" +
                  std::to_string(options.max_viewers) + "); close one and reload");
      res.set_header("Retry-After", "2");
      return;
    }
    viewers.push_back(viewer);
    ++connections;
    if (latest) {
      viewer->queue.push(latest);  // the pose now, before the next sample
    }
  }
  if (detail::ConnectionStream* connection = detail::HttpConnections::current()) {
    connection->stream_response();
    connection->limit_send_buffer(kStreamSendBuffer);
  }
  common_headers(res);
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
  // Exactly "text/event-stream": cpp-httplib compresses other text types,
  // which would hold samples back in the compressor.
  res.set_chunked_content_provider(
      "text/event-stream",
      [this, viewer, state = std::make_shared<StreamState>()](
          std::size_t, httplib::DataSink& sink) { return write_events(*state, *viewer, sink); },
      [this, viewer](bool) { remove_viewer(viewer); });
}

// Called again and again by cpp-httplib's worker for one /events response
// until it returns false (or a write fails). Each call waits for samples
// or the next heartbeat, so it never spins; it waits only on this viewer's
// queue, so a slow viewer holds up nobody else.
bool WebView::Impl::write_events(StreamState& state, Viewer& viewer,
                                 httplib::DataSink& sink) const {
  state.out.clear();
  if (!state.started) {
    state.started = true;
    state.next_beat = Clock::now() + heartbeat_period;
    state.out = sse_retry(kReconnectDelay) + sse_comment("swingspin browser view");
    return sink.write(state.out.data(), state.out.size());
  }
  state.batch.clear();
  const MessageQueue::Wait waited = viewer.queue.wait_pop_all(state.batch, state.next_beat);
  if (waited == MessageQueue::Wait::closed) {
    return false;  // stop(): end the response
  }
  for (const MessageQueue::Message& m : state.batch) {
    state.out += *m;
  }
  const Clock::time_point now = Clock::now();
  if (now >= state.next_beat) {
    state.out += heartbeat();
    state.next_beat = std::max(state.next_beat + heartbeat_period, now);
  }
  if (state.out.empty()) {
    return true;
  }
  return sink.write(state.out.data(), state.out.size());
}

std::string WebView::Impl::heartbeat() const {
  std::uint64_t count = 0;
  {
    const std::lock_guard lock(mutex);
    count = published;
  }
  const double t_s = std::chrono::duration<double>(Clock::now() - started).count();
  return sse_message(json{{"t_s", t_s}, {"published", count}}.dump(), "heartbeat");
}

void WebView::Impl::remove_viewer(const std::shared_ptr<Viewer>& viewer) {
  const std::lock_guard lock(mutex);
  const auto it = std::find(viewers.begin(), viewers.end(), viewer);
  if (it != viewers.end()) {
    dropped_by_gone_viewers += viewer->queue.dropped();
    viewers.erase(it);
  }
}

WebViewStats WebView::Impl::stats() const {
  const std::lock_guard lock(mutex);
  WebViewStats s;
  s.viewers = viewers.size();
  s.published = published;
  s.connections = connections;
  s.dropped = dropped_by_gone_viewers;
  for (const auto& v : viewers) {
    s.dropped += v->queue.dropped();
  }
  const detail::ConnectionCounts c = server->counts();
  s.open_connections = c.open;
  s.refused_connections = c.refused;
  s.timed_out_connections = c.timed_out;
  return s;
}

void WebView::Impl::stop() {
  const std::lock_guard stop_lock(stop_mutex);
  if (stopped) {
    return;
  }
  stopped = true;
  {
    const std::lock_guard lock(mutex);
    stopping = true;
    for (const auto& v : viewers) {
      v->queue.close();
    }
  }
  server->stop_all();
  if (listener.joinable()) {
    listener.join();
  }
}

Result<std::unique_ptr<WebView>> WebView::start(const WebViewOptions& options) {
  auto where = check_listen_address(options.address, options.port, options.allow_remote);
  if (!where) {
    return where.error();
  }
  if (options.max_viewers == 0 || options.queue_capacity == 0) {
    return Error{ErrorCode::out_of_range,
                 "the browser view needs room for at least one page and one sample per page"};
  }
  if (options.max_connections < options.max_viewers + kMinSpareConnections) {
    return Error{ErrorCode::out_of_range,
                 "the browser view needs at least " + std::to_string(kMinSpareConnections) +
                     " connections beyond its " + std::to_string(options.max_viewers) +
                     " pages' streams (max_connections " + std::to_string(options.max_connections) +
                     ")"};
  }
  if (!(options.heartbeat_period_s >= 0.05 && options.heartbeat_period_s <= 60.0)) {
    return Error{ErrorCode::out_of_range,
                 "the browser view's heartbeat period must be between 0.05 and 60 s"};
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->where = *where;
  impl->heartbeat_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options.heartbeat_period_s));
  impl->configure();

  const std::string shown = local_url(options.address, options.port);
  if (options.port == 0) {
    impl->port = impl->server->bind_to_any_port(options.address);
    if (impl->port <= 0) {
      return Error{ErrorCode::io, "cannot listen on " + options.address +
                                      " (any port): is it an address of this computer?"};
    }
  } else {
    if (!impl->server->bind_to_port(options.address, options.port)) {
      return Error{ErrorCode::io, "cannot listen on " + shown +
                                      ": the port is in use or the address is not this "
                                      "computer's (try port 0 for any free port)"};
    }
    impl->port = options.port;
  }
  if (!impl->server->raise_backlog()) {
    return Error{ErrorCode::io, "cannot listen on " + shown + ": " + std::strerror(errno)};
  }
  Impl& running = *impl;
  impl->listener = std::thread([&running] { running.server->listen_after_bind(); });
  // stop() is a no-op until the accept loop runs: wait for it, so that a
  // stop right after start cannot leave the listener running.
  const Clock::time_point deadline = Clock::now() + std::chrono::seconds(5);
  while (!impl->server->is_running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!impl->server->is_running()) {
    impl->stop();
    return Error{ErrorCode::io, "the browser view's server did not start on " + shown};
  }
  return std::unique_ptr<WebView>(new WebView(std::move(impl)));
}

WebView::WebView(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

WebView::~WebView() {
  impl_->stop();
}

void WebView::publish(const nlohmann::json& sample) {
  // Serialised once for every viewer; text that is not UTF-8 (a device
  // name) is replaced rather than thrown over.
  auto message = std::make_shared<const std::string>(
      sse_message(sample.dump(-1, ' ', false, json::error_handler_t::replace)));
  const std::lock_guard lock(impl_->mutex);
  if (impl_->stopping) {
    return;
  }
  ++impl_->published;
  impl_->latest = message;
  for (const auto& v : impl_->viewers) {
    v->queue.push(message);
  }
}

void WebView::stop() {
  impl_->stop();
}

int WebView::port() const noexcept {
  return impl_->port;
}

const std::string& WebView::address() const noexcept {
  return impl_->where.address;
}

std::string WebView::url() const {
  return local_url(impl_->where.address, impl_->port);
}

WebViewStats WebView::stats() const {
  return impl_->stats();
}

}  // namespace swingspin::web
