// A real mosquitto broker for the tests (Debian's mosquitto): started on a
// free loopback port with a generated configuration (anonymous clients
// off, a password file made with mosquitto_passwd, an ACL), stopped and
// restarted at will; and mosquitto_sub, Debian's client, as the independent
// subscriber. Readiness is an event: the broker accepts a TCP connection,
// the subscriber prints the broker's SUBACK.
//
// Users: lab1/secret1 (reads and writes swingspin/lab1/#, reads
// swingspin/#), viewer/viewpw (reads swingspin/#).
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace swingspin::test {

inline bool tcp_accepts(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

inline int free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

inline pid_t spawn(const std::vector<std::string>& argv, const std::string& out_path,
                   int* stdout_pipe = nullptr) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  int p[2] = {-1, -1};
  if (stdout_pipe != nullptr) {
    if (::pipe(p) != 0) {
      return -1;
    }
    posix_spawn_file_actions_adddup2(&fa, p[1], 1);
    posix_spawn_file_actions_addclose(&fa, p[0]);
    posix_spawn_file_actions_addopen(&fa, 2, out_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  } else {
    posix_spawn_file_actions_addopen(&fa, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
  }
  std::vector<char*> args;
  for (const std::string& a : argv) {
    args.push_back(const_cast<char*>(a.c_str()));
  }
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (stdout_pipe != nullptr) {
    ::close(p[1]);
    *stdout_pipe = p[0];
  }
  return rc == 0 ? pid : -1;
}

/// Polls `ready` (a state, not a time) until it holds or the hang guard
/// of `guard_s` of wall time passes.
inline bool eventually(const std::function<bool()>& ready, double guard_s = 60.0) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(guard_s);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > give_up) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

class MosquittoBroker {
 public:
  MosquittoBroker() : dir_(make_dir()), port_(free_loopback_port()) {
    const std::string pw = (dir_ / "passwords").string();
    run({"mosquitto_passwd", "-b", "-c", pw, "lab1", "secret1"});
    run({"mosquitto_passwd", "-b", pw, "viewer", "viewpw"});
    std::ofstream(dir_ / "acl") << "user lab1\n"
                                   "topic readwrite swingspin/lab1/#\n"
                                   "topic read swingspin/#\n"
                                   "user viewer\n"
                                   "topic read swingspin/#\n";
    std::ofstream(dir_ / "mosquitto.conf") << "listener " << port_ << " 127.0.0.1\n"
                                           << "allow_anonymous false\n"
                                           << "password_file " << pw << "\n"
                                           << "acl_file " << (dir_ / "acl").string() << "\n"
                                           << "persistence false\n"
                                           << "log_dest stdout\n";
  }
  ~MosquittoBroker() {
    stop();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  MosquittoBroker(const MosquittoBroker&) = delete;
  MosquittoBroker& operator=(const MosquittoBroker&) = delete;

  /// Starts it and waits until it accepts connections.
  bool start() {
    pid_ = spawn({"mosquitto", "-c", (dir_ / "mosquitto.conf").string()}, log_path());
    return pid_ > 0 && eventually([&] { return tcp_accepts(port_); });
  }
  /// SIGKILL, then reaped: the port is closed when this returns.
  void kill() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
  }
  void stop() { kill(); }
  /// SIGSTOP: the broker keeps its connections but reads and answers
  /// nothing (a stalled network); thaw() is SIGCONT.
  void freeze() const {
    if (pid_ > 0) {
      ::kill(pid_, SIGSTOP);
    }
  }
  void thaw() const {
    if (pid_ > 0) {
      ::kill(pid_, SIGCONT);
    }
  }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string url() const { return "mqtt://127.0.0.1:" + std::to_string(port_); }
  [[nodiscard]] std::string log_path() const { return (dir_ / "mosquitto.log").string(); }
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  /// A credentials file (two lines) in the broker's folder.
  [[nodiscard]] std::string credentials_file(const std::string& user, const std::string& pw) const {
    const std::string path = (dir_ / ("cred-" + user + "-" + pw)).string();
    std::ofstream(path) << user << "\n" << pw << "\n";
    return path;
  }

 private:
  static std::filesystem::path make_dir() {
    std::string t = (std::filesystem::temp_directory_path() / "swingspin-mqtt-XXXXXX").string();
    if (::mkdtemp(t.data()) == nullptr) {
      std::abort();
    }
    // Started as root, mosquitto drops to its own user: it must be able to
    // read its configuration, password file and ACL here.
    std::filesystem::permissions(
        t, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
               std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
               std::filesystem::perms::others_exec);
    return t;
  }
  void run(const std::vector<std::string>& argv) const {
    const pid_t pid = spawn(argv, (dir_ / "setup.log").string());
    int status = 0;
    ::waitpid(pid, &status, 0);
  }
  std::filesystem::path dir_;
  int port_;
  pid_t pid_ = -1;
};

/// mosquitto_sub on `topic` (MQTT 5, -v: "TOPIC PAYLOAD" lines), as the
/// user viewer. Lines are collected on a thread; ready once the broker's
/// SUBACK was printed.
class Subscriber {
 public:
  Subscriber(const MosquittoBroker& broker, const std::string& topic,
             const std::string& user = "viewer", const std::string& pw = "viewpw") {
    // Line-buffered (stdbuf): mosquitto_sub's debug lines, the SUBACK
    // among them, would otherwise wait in a pipe's full buffer.
    pid_ = spawn(
        {"stdbuf", "-oL", "mosquitto_sub", "-h", "127.0.0.1", "-p", std::to_string(broker.port()),
         "-u", user, "-P", pw, "-V", "5", "-q", "1", "-t", topic, "-v", "-d"},
        (broker.dir() / "sub.log").string(), &fd_);
    reader_ = std::thread([this] { read_lines(); });
  }
  ~Subscriber() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (reader_.joinable()) {
      reader_.join();
    }
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;

  /// Until the broker acknowledged the subscription.
  bool ready(double guard_s = 60.0) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, std::chrono::duration<double>(guard_s), [&] { return subscribed_; });
  }
  /// Until `n` messages (lines "TOPIC PAYLOAD") have come; returns them.
  std::vector<std::pair<std::string, std::string>> wait_messages(std::size_t n,
                                                                 double guard_s = 60.0) {
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, std::chrono::duration<double>(guard_s),
                 [&] { return messages_.size() >= n || ended_; });
    return messages_;
  }
  std::vector<std::pair<std::string, std::string>> messages() {
    const std::lock_guard lock(mu_);
    return messages_;
  }

 private:
  void read_lines() {
    std::string pending;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) {
        break;
      }
      pending.append(buf, static_cast<std::size_t>(n));
      for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
        const std::string line = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        const std::lock_guard lock(mu_);
        if (line.find("received SUBACK") != std::string::npos) {
          subscribed_ = true;
        } else if (line.rfind("swingspin/", 0) == 0) {
          const std::size_t sp = line.find(' ');
          messages_.emplace_back(line.substr(0, sp),
                                 sp == std::string::npos ? "" : line.substr(sp + 1));
        }
        cv_.notify_all();
      }
    }
    const std::lock_guard lock(mu_);
    ended_ = true;
    cv_.notify_all();
  }
  pid_t pid_ = -1;
  int fd_ = -1;
  std::thread reader_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool subscribed_ = false;
  bool ended_ = false;
  std::vector<std::pair<std::string, std::string>> messages_;
};

}  // namespace swingspin::test
