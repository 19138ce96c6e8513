// A small HTTP/1.1 client over a raw socket, for the browser view's tests:
// it reads the event stream as a browser receives it (chunked transfer
// coding, RFC 9112 section 7.1; event-stream parsing, WHATWG HTML 9.2.5),
// and it can also connect and never read, like a stalled viewer.
// Written from the specifications, independently of the server's framing.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace swingspin::web::test {

struct HttpHead {
  int status = 0;
  std::map<std::string, std::string> headers;  ///< names lower-cased (the last of each)
  int connection_headers = 0;                  ///< how many Connection lines came
};

struct SseEvent {
  std::string event;  ///< "" for an unnamed (message) event
  std::string data;
};

// Event-stream parser (HTML 9.2.5/9.2.6): lines end at CR, LF or CRLF;
// "field: value" with one leading space stripped; a blank line dispatches.
class SseParser {
 public:
  std::vector<SseEvent> feed(std::string_view bytes) {
    std::vector<SseEvent> out;
    for (const char c : bytes) {
      if (after_cr_ && c == '\n') {
        after_cr_ = false;
        continue;
      }
      after_cr_ = c == '\r';
      if (c == '\r' || c == '\n') {
        line(out);
        current_.clear();
      } else {
        current_.push_back(c);
      }
    }
    return out;
  }
  [[nodiscard]] std::optional<long> retry_ms() const { return retry_ms_; }
  [[nodiscard]] int comments() const { return comments_; }

 private:
  void line(std::vector<SseEvent>& out) {
    if (current_.empty()) {
      if (has_data_) {
        if (!data_.empty() && data_.back() == '\n') {
          data_.pop_back();
        }
        out.push_back({event_, data_});
      }
      data_.clear();
      event_.clear();
      has_data_ = false;
      return;
    }
    if (current_.front() == ':') {
      ++comments_;
      return;
    }
    const std::size_t colon = current_.find(':');
    const std::string field = current_.substr(0, colon);
    std::string value = colon == std::string::npos ? "" : current_.substr(colon + 1);
    if (!value.empty() && value.front() == ' ') {
      value.erase(0, 1);
    }
    if (field == "data") {
      data_ += value + "\n";
      has_data_ = true;
    } else if (field == "event") {
      event_ = value;
    } else if (field == "retry") {
      retry_ms_ = std::strtol(value.c_str(), nullptr, 10);
    }
  }

  std::string current_;
  bool after_cr_ = false;
  std::string data_;
  std::string event_;
  bool has_data_ = false;
  std::optional<long> retry_ms_;
  int comments_ = 0;
};

// Chunked transfer coding decoder (RFC 9112 7.1): size in hex, optional
// extensions after ';', CRLF, data, CRLF; a zero size ends the body.
class ChunkDecoder {
 public:
  std::string feed(std::string_view bytes) {
    std::string out;
    buffer_.append(bytes);
    while (true) {
      if (remaining_ == 0) {
        const std::size_t eol = buffer_.find("\r\n");
        if (eol == std::string::npos) {
          break;
        }
        if (need_crlf_) {
          buffer_.erase(0, eol + 2);
          need_crlf_ = false;
          continue;
        }
        remaining_ = std::strtoul(buffer_.substr(0, eol).c_str(), nullptr, 16);
        buffer_.erase(0, eol + 2);
        if (remaining_ == 0) {
          ended_ = true;
          break;
        }
      }
      const std::size_t take = std::min(remaining_, buffer_.size());
      out.append(buffer_, 0, take);
      buffer_.erase(0, take);
      remaining_ -= take;
      if (remaining_ == 0) {
        need_crlf_ = true;
      } else {
        break;
      }
    }
    return out;
  }
  [[nodiscard]] bool ended() const { return ended_; }

 private:
  std::string buffer_;
  std::size_t remaining_ = 0;
  bool need_crlf_ = false;
  bool ended_ = false;
};

class RawConnection {
 public:
  /// Connects to 127.0.0.1:port; a receive buffer size > 0 is set first
  /// (small: a stalled viewer fills up sooner).
  explicit RawConnection(int port, int receive_buffer = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (receive_buffer > 0) {
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  ~RawConnection() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }

  [[nodiscard]] bool connected() const { return connected_; }

  bool send_all(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n <= 0) {
        return false;
      }
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  bool get(std::string_view path, std::string_view host = "127.0.0.1") {
    return send_all("GET " + std::string(path) + " HTTP/1.1\r\nHost: " + std::string(host) +
                    "\r\nAccept: text/event-stream\r\n\r\n");
  }

  /// Reads what arrives within timeout_s (at least one read); "" on
  /// timeout, nullopt on end of stream or error.
  std::optional<std::string> read_some(double timeout_s) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(timeout_s * 1000.0));
    if (ready == 0) {
      return std::string();
    }
    char buf[16384];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      return std::nullopt;
    }
    return std::string(buf, static_cast<std::size_t>(n));
  }

  /// Reads the status line and headers; body bytes already received stay
  /// in body_start().
  std::optional<HttpHead> read_head(double timeout_s) {
    const auto deadline = clock::now() + std::chrono::duration<double>(timeout_s);
    while (raw_.find("\r\n\r\n") == std::string::npos) {
      if (clock::now() > deadline) {
        return std::nullopt;
      }
      auto got = read_some(0.1);
      if (!got) {
        return std::nullopt;
      }
      raw_ += *got;
    }
    const std::size_t end = raw_.find("\r\n\r\n");
    HttpHead head;
    std::size_t pos = raw_.find("\r\n");
    const std::string status_line = raw_.substr(0, pos);
    head.status = std::atoi(status_line.substr(status_line.find(' ') + 1).c_str());
    while (pos < end) {
      const std::size_t next = raw_.find("\r\n", pos + 2);
      const std::string line = raw_.substr(pos + 2, next - pos - 2);
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) {
        std::string name = line.substr(0, colon);
        for (char& c : name) {
          c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        }
        std::string value = line.substr(colon + 1);
        value.erase(0, value.find_first_not_of(' '));
        head.connection_headers += name == "connection" ? 1 : 0;
        head.headers[name] = value;
      }
      pos = next;
    }
    body_ = raw_.substr(end + 4);
    return head;
  }

  /// Body bytes received together with the headers.
  std::string take_body_start() { return std::exchange(body_, std::string()); }

 private:
  using clock = std::chrono::steady_clock;
  int fd_ = -1;
  bool connected_ = false;
  std::string raw_;
  std::string body_;
};

/// An event-stream reader on a raw connection: GET /events, then events.
class EventStreamReader {
 public:
  explicit EventStreamReader(int port, std::string_view host = "127.0.0.1") : conn_(port) {
    if (conn_.connected() && conn_.get("/events", host)) {
      head_ = conn_.read_head(30.0);
      if (head_) {
        pending_ = parser_.feed(chunks_.feed(conn_.take_body_start()));
      }
    }
  }
  [[nodiscard]] const std::optional<HttpHead>& head() const { return head_; }
  [[nodiscard]] const SseParser& parser() const { return parser_; }

  /// Events until `want` of them matched `pred` or timeout_s passed;
  /// returns every event read (matching or not).
  template <class Pred>
  std::vector<SseEvent> read_until(std::size_t want, Pred pred, double timeout_s) {
    std::vector<SseEvent> all;
    std::size_t matched = 0;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    auto take = [&](std::vector<SseEvent>& evs) {
      for (SseEvent& e : evs) {
        matched += pred(e) ? 1U : 0U;
        all.push_back(std::move(e));
      }
      evs.clear();
    };
    take(pending_);
    while (matched < want && std::chrono::steady_clock::now() < deadline) {
      auto got = conn_.read_some(0.05);
      if (!got) {
        ended_ = true;
        break;
      }
      auto evs = parser_.feed(chunks_.feed(*got));
      take(evs);
    }
    return all;
  }
  /// True once the server closed the stream.
  [[nodiscard]] bool ended() const { return ended_ || chunks_.ended(); }
  RawConnection& connection() { return conn_; }

 private:
  RawConnection conn_;
  std::optional<HttpHead> head_;
  SseParser parser_;
  ChunkDecoder chunks_;
  std::vector<SseEvent> pending_;
  bool ended_ = false;
};

}  // namespace swingspin::web::test
