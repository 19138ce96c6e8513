#include "http_connections.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <system_error>
#include <utility>

namespace swingspin::web::detail {
namespace {

constexpr std::size_t kReadBuffer = 4096;

thread_local bool t_refusing = false;
thread_local ConnectionStream* t_current = nullptr;

int poll_ms(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::clamp<std::chrono::milliseconds::rep>(left.count(), 0, 60'000));
}

void address_of(const sockaddr_storage& addr, std::string& ip, int& port) {
  std::array<char, INET6_ADDRSTRLEN> text{};
  if (addr.ss_family == AF_INET) {
    const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
    ::inet_ntop(AF_INET, &a->sin_addr, text.data(), text.size());
    port = ntohs(a->sin_port);
  } else if (addr.ss_family == AF_INET6) {
    const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
    ::inet_ntop(AF_INET6, &a->sin6_addr, text.data(), text.size());
    port = ntohs(a->sin6_port);
  } else {
    port = 0;
  }
  ip = text.data();
}

// The answer to a connection beyond max_connections, written without
// waiting: the client gets it if its socket has room, which a new one has.
constexpr std::string_view kBusy =
    "HTTP/1.1 503 Service Unavailable\r\n"
    "Content-Type: text/plain; charset=utf-8\r\n"
    "Content-Length: 62\r\n"
    "Retry-After: 1\r\n"
    "Connection: close\r\n"
    "\r\n"
    "the swingspin browser view is busy: too many connections open\n";
static_assert(kBusy.size() - kBusy.find("\r\n\r\n") - 4 == 62);

}  // namespace

// --- ConnectionStream ------------------------------------------------------

ConnectionStream::ConnectionStream(socket_t sock, int stop_fd, const ConnectionLimits& limits)
    : sock_(sock), stop_fd_(stop_fd), limits_(limits), buffer_(kReadBuffer) {
  begin_request();
}

ConnectionStream::Ready ConnectionStream::wait(short events, Clock::time_point deadline) const {
  for (;;) {
    std::array<pollfd, 2> fds = {{{sock_, events, 0}, {stop_fd_, POLLIN, 0}}};
    const int n = ::poll(fds.data(), fds.size(), poll_ms(deadline));
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return Ready::error;
    }
    if ((fds[1].revents & POLLIN) != 0) {
      return Ready::stopping;
    }
    if (n == 0) {
      if (Clock::now() < deadline) {
        continue;  // poll's timeout is capped at a minute
      }
      timed_out_ = true;
      return Ready::timeout;
    }
    if ((fds[0].revents & (events | POLLHUP | POLLERR)) != 0) {
      return (fds[0].revents & POLLERR) != 0 && (fds[0].revents & events) == 0 ? Ready::error
                                                                               : Ready::yes;
    }
  }
}

ConnectionStream::Wait ConnectionStream::wait_for_request(std::chrono::milliseconds limit) {
  if (buffer_begin_ < buffer_end_) {
    return Wait::ready;  // a pipelined request is already here
  }
  switch (wait(POLLIN, Clock::now() + limit)) {
    case Ready::yes:
      break;
    case Ready::timeout:
      return Wait::timeout;
    case Ready::stopping:
      return Wait::stopping;
    case Ready::error:
      return Wait::closed;
  }
  // Readable: data, or the client closed (a zero-length read). Nothing
  // after all (a spurious wake): the request's own deadline covers it.
  char byte = 0;
  const ssize_t n = ::recv(sock_, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
    return Wait::ready;
  }
  return n > 0 ? Wait::ready : Wait::closed;
}

void ConnectionStream::begin_request() {
  read_deadline_ = Clock::now() + limits_.request_timeout;
  request_bytes_ = 0;
  writing_ = false;
  streaming_ = false;
}

bool ConnectionStream::is_readable() const {
  if (buffer_begin_ < buffer_end_) {
    return true;
  }
  return wait(POLLIN, read_deadline_) == Ready::yes;
}

bool ConnectionStream::is_writable() const {
  const Clock::time_point progress = Clock::now() + limits_.write_timeout;
  const Clock::time_point deadline =
      writing_ && !streaming_ ? std::min(progress, write_deadline_) : progress;
  if (wait(POLLOUT, deadline) != Ready::yes) {
    return false;
  }
  char byte = 0;
  const ssize_t n = ::recv(sock_, &byte, 1, MSG_PEEK | MSG_DONTWAIT);
  return n > 0 || (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK));  // 0: closed
}

ssize_t ConnectionStream::read(char* ptr, size_t size) {
  if (size == 0) {
    return 0;
  }
  if (Clock::now() >= read_deadline_) {
    timed_out_ = true;  // however fast its bytes come: the request is too slow as a whole
    return -1;
  }
  while (buffer_begin_ == buffer_end_) {
    if (wait(POLLIN, read_deadline_) != Ready::yes) {
      return -1;
    }
    const ssize_t n = ::recv(sock_, buffer_.data(), buffer_.size(), MSG_DONTWAIT);
    if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) {
      continue;
    }
    if (n <= 0) {
      return n;
    }
    buffer_begin_ = 0;
    buffer_end_ = static_cast<std::size_t>(n);
  }
  const std::size_t take = std::min(size, buffer_end_ - buffer_begin_);
  if (request_bytes_ + take > limits_.max_request_bytes) {
    return -1;  // a request this large is not one the page makes
  }
  std::memcpy(ptr, buffer_.data() + buffer_begin_, take);
  buffer_begin_ += take;
  request_bytes_ += take;
  return static_cast<ssize_t>(take);
}

ssize_t ConnectionStream::write(const char* ptr, size_t size) {
  if (!writing_) {
    writing_ = true;
    write_deadline_ = Clock::now() + limits_.response_timeout;
  }
  // What the socket takes now, once it takes anything: a client that reads
  // nothing for write_timeout, or a response past response_timeout, ends.
  for (;;) {
    const Clock::time_point progress = Clock::now() + limits_.write_timeout;
    const Clock::time_point deadline = streaming_ ? progress : std::min(progress, write_deadline_);
    if (wait(POLLOUT, deadline) != Ready::yes) {
      return -1;
    }
    const ssize_t n = ::send(sock_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) {
      continue;
    }
    return n;
  }
}

void ConnectionStream::limit_send_buffer(int bytes) const noexcept {
  ::setsockopt(sock_, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
}

void ConnectionStream::get_remote_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (::getpeername(sock_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    ip.clear();
    port = 0;
    return;
  }
  address_of(addr, ip, port);
}

void ConnectionStream::get_local_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (::getsockname(sock_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    ip.clear();
    port = 0;
    return;
  }
  address_of(addr, ip, port);
}

// --- ConnectionThreads -----------------------------------------------------

ConnectionThreads::ConnectionThreads(std::size_t max_threads) : max_threads_(max_threads) {}

ConnectionThreads::~ConnectionThreads() {
  shutdown();
}

bool ConnectionThreads::refusing() noexcept {
  return t_refusing;
}

void ConnectionThreads::enqueue(std::function<void()> fn) {
  {
    std::unique_lock lock(mutex_);
    if (!shutdown_) {
      if (jobs_.size() < idle_) {
        jobs_.push_back(std::move(fn));
        lock.unlock();
        ready_.notify_one();
        return;
      }
      if (threads_.size() < max_threads_) {
        try {
          threads_.emplace_back([this] { work(); });
          jobs_.push_back(std::move(fn));
          return;
        } catch (const std::system_error&) {
          // No thread to be had: refused below, like a full house.
        }
      }
    }
  }
  t_refusing = true;
  fn();
  t_refusing = false;
}

void ConnectionThreads::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    ++idle_;
    ready_.wait(lock, [this] { return shutdown_ || !jobs_.empty(); });
    --idle_;
    if (jobs_.empty()) {
      return;  // shut down, nothing left to run
    }
    std::function<void()> fn = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    fn();
    lock.lock();
  }
}

void ConnectionThreads::shutdown() {
  std::vector<std::thread> threads;
  {
    const std::lock_guard lock(mutex_);
    shutdown_ = true;
    threads.swap(threads_);
  }
  ready_.notify_all();
  for (std::thread& t : threads) {
    t.join();
  }
}

// --- HttpConnections -------------------------------------------------------

HttpConnections::HttpConnections(const ConnectionLimits& limits)
    : limits_(limits), stop_fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
  const std::size_t max_threads = limits_.max_connections;
  new_task_queue = [max_threads] { return new ConnectionThreads(max_threads); };
  // What cpp-httplib advertises in its Keep-Alive header; the connection
  // loop below keeps to the same figures.
  set_keep_alive_max_count(limits_.keep_alive_max);
  set_keep_alive_timeout(std::max<time_t>(
      1, std::chrono::duration_cast<std::chrono::seconds>(limits_.idle_timeout).count()));
}

HttpConnections::~HttpConnections() {
  if (stop_fd_ >= 0) {
    ::close(stop_fd_);
  }
}

bool HttpConnections::raise_backlog() {
  const socket_t sock = svr_sock_;
  if (sock == INVALID_SOCKET) {
    return false;
  }
  if (::listen(sock, limits_.listen_backlog) == 0) {
    return true;
  }
  // Not listening after all: the socket is closed here (cpp-httplib's
  // stop() closes it only once it runs).
  const int error = errno;
  ::close(svr_sock_.exchange(INVALID_SOCKET));
  errno = error;
  return false;
}

void HttpConnections::stop_all() {
  if (stop_fd_ >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);
  }
  stop();
}

ConnectionCounts HttpConnections::counts() const {
  const std::lock_guard lock(counts_mutex_);
  return counts_;
}

ConnectionStream* HttpConnections::current() noexcept {
  return t_current;
}

void HttpConnections::refuse(socket_t sock) {
  // Counted before the answer goes out, so whoever has read the 503 finds
  // it in the counts.
  {
    const std::lock_guard lock(counts_mutex_);
    ++counts_.refused;
  }
  // Never blocks the accepting thread: what the socket takes now is sent.
  [[maybe_unused]] const ssize_t n =
      ::send(sock, kBusy.data(), kBusy.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
}

bool HttpConnections::process_and_close_socket(socket_t sock) {
  if (ConnectionThreads::refusing() || stop_fd_ < 0) {
    refuse(sock);
    return false;
  }
  {
    const std::lock_guard lock(counts_mutex_);
    ++counts_.open;
    ++counts_.accepted;
  }
  ConnectionStream stream(sock, stop_fd_, limits_);
  bool ok = true;
  for (std::size_t served = 0; served < limits_.keep_alive_max; ++served) {
    if (stream.wait_for_request(limits_.idle_timeout) != ConnectionStream::Wait::ready) {
      break;
    }
    stream.begin_request();
    const bool last = served + 1 == limits_.keep_alive_max;
    bool closed = false;
    t_current = &stream;
    ok = process_request(stream, last, closed, nullptr);
    t_current = nullptr;
    if (!ok || closed || stream.close_after() || stream.timed_out()) {
      break;
    }
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  const std::lock_guard lock(counts_mutex_);
  --counts_.open;
  if (stream.timed_out()) {
    ++counts_.timed_out;
  }
  return ok;
}

}  // namespace swingspin::web::detail
