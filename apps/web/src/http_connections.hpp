// How the browser view's server runs its connections (private to
// swingspin::web): cpp-httplib parses requests and writes responses; this
// decides how many connections run at once and how long each may take.
//
// cpp-httplib 0.11.4 (Debian 12) hands every accepted connection to a
// thread pool that queues without bound behind busy workers, reads a
// request with a timeout per read only (a client that trickles a byte
// every few seconds holds a worker for good), holds an idle keep-alive
// connection for its keep-alive timeout, and listens with a backlog of 5.
// A few clients that never read, send nothing or trickle a request then
// keep every other page waiting. Here instead:
//
// - every accepted connection gets a thread at once, up to
//   `max_connections`; beyond that a connection is answered 503 on the
//   accepting thread without waiting for it (a non-blocking write) and
//   closed, so nothing ever queues;
// - a connection waits at most `idle_timeout` for each request (the first
//   one too); a request head and body must arrive within
//   `request_timeout` of its first byte and be at most
//   `max_request_bytes`; a response other than an event stream must be
//   written within `response_timeout`, and every write must make progress
//   within `write_timeout`;
// - a connection serves at most `keep_alive_max` requests; a response
//   that says "Connection: close" closes it;
// - stop() wakes every wait at once (an eventfd in every poll).
//
// Threading: the server's own threads; HttpConnections::current() is the
// connection the calling handler runs on (thread-local).
#pragma once

#include <sys/socket.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

// httplib.h after the standard headers; see web_view.cpp for Eigen's `_res`.
#include <httplib.h>

namespace swingspin::web::detail {

using Clock = std::chrono::steady_clock;

struct ConnectionLimits {
  std::size_t max_connections = 64;
  std::chrono::milliseconds idle_timeout{2000};
  std::chrono::milliseconds request_timeout{2000};
  std::chrono::milliseconds write_timeout{2000};
  std::chrono::milliseconds response_timeout{30000};
  std::size_t max_request_bytes = std::size_t{64} * 1024;
  std::size_t keep_alive_max = 100;
  int listen_backlog = 1024;
};

struct ConnectionCounts {
  std::size_t open = 0;         ///< connections being served now
  std::uint64_t accepted = 0;   ///< given a thread since start
  std::uint64_t refused = 0;    ///< answered 503 at once: every thread busy
  std::uint64_t timed_out = 0;  ///< closed for a limit (idle, request, write, response)
};

/// One connection as cpp-httplib's Stream: buffered reads and writes on
/// the socket, bounded by the limits above and woken by stop.
class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(socket_t sock, int stop_fd, const ConnectionLimits& limits);

  bool is_readable() const override;
  bool is_writable() const override;
  ssize_t read(char* ptr, size_t size) override;
  ssize_t write(const char* ptr, size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  socket_t socket() const override { return sock_; }

  enum class Wait : std::uint8_t { ready, timeout, closed, stopping };
  /// Waits up to `limit` for the next request's first byte.
  Wait wait_for_request(std::chrono::milliseconds limit);
  /// A new request: its read deadline and byte budget start now.
  void begin_request();
  /// The response is an event stream: no overall deadline (each write
  /// still must make progress within write_timeout).
  void stream_response() noexcept { streaming_ = true; }
  /// A smaller kernel send buffer (an event stream: a client that stops
  /// reading fills it sooner, and is dropped write_timeout later).
  void limit_send_buffer(int bytes) const noexcept;
  /// Close once this response is written.
  void close_after_response() noexcept { close_after_ = true; }
  [[nodiscard]] bool close_after() const noexcept { return close_after_; }
  /// True once a limit ended a read or a write.
  [[nodiscard]] bool timed_out() const noexcept { return timed_out_; }

 private:
  enum class Ready : std::uint8_t { yes, timeout, error, stopping };
  Ready wait(short events, Clock::time_point deadline) const;

  socket_t sock_;
  int stop_fd_;
  const ConnectionLimits& limits_;
  Clock::time_point read_deadline_{};
  Clock::time_point write_deadline_{};
  bool writing_ = false;
  bool streaming_ = false;
  bool close_after_ = false;
  mutable bool timed_out_ = false;
  std::size_t request_bytes_ = 0;
  std::vector<char> buffer_;
  std::size_t buffer_begin_ = 0;
  std::size_t buffer_end_ = 0;
};

/// cpp-httplib's task queue for the server: a thread per connection, up
/// to a maximum, created as needed and kept; when every one is busy the
/// task runs at once on the calling (accepting) thread with refusing()
/// true, so that the connection can be answered without waiting for it.
class ConnectionThreads final : public httplib::TaskQueue {
 public:
  explicit ConnectionThreads(std::size_t max_threads);
  ConnectionThreads(const ConnectionThreads&) = delete;
  ConnectionThreads& operator=(const ConnectionThreads&) = delete;
  ConnectionThreads(ConnectionThreads&&) = delete;
  ConnectionThreads& operator=(ConnectionThreads&&) = delete;
  ~ConnectionThreads() override;

  void enqueue(std::function<void()> fn) override;
  void shutdown() override;

  /// True while a task runs refused (on the accepting thread).
  static bool refusing() noexcept;

 private:
  void work();

  const std::size_t max_threads_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  std::size_t idle_ = 0;
  bool shutdown_ = false;
};

/// The server: cpp-httplib's routing and request handling over
/// ConnectionStream, each connection run by ConnectionThreads.
class HttpConnections final : public httplib::Server {
 public:
  explicit HttpConnections(const ConnectionLimits& limits);
  HttpConnections(const HttpConnections&) = delete;
  HttpConnections& operator=(const HttpConnections&) = delete;
  HttpConnections(HttpConnections&&) = delete;
  HttpConnections& operator=(HttpConnections&&) = delete;
  ~HttpConnections() override;

  /// After bind_to_port / bind_to_any_port: the listen backlog raised to
  /// the limits' (cpp-httplib listens with 5). False if it fails (errno
  /// says why; the socket is closed then).
  bool raise_backlog();
  /// Wakes every connection's wait and stops listening.
  void stop_all();

  [[nodiscard]] ConnectionCounts counts() const;

  /// The connection the calling handler runs on; null outside one.
  static ConnectionStream* current() noexcept;

 private:
  bool process_and_close_socket(socket_t sock) override;
  void refuse(socket_t sock);

  ConnectionLimits limits_;
  int stop_fd_ = -1;
  mutable std::mutex counts_mutex_;
  ConnectionCounts counts_;
};

}  // namespace swingspin::web::detail
