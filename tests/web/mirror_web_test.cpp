// `swingspin mirror --web` as a user runs it: the real binary (the simulated
// student arm and the simulated model, in process), its browser view read
// over a raw socket the way the page reads it (raw_http.hpp). Checked: the
// event stream carries the mirror's reports with both arms and the
// tracking error under the names docs/MIRROR.md ("JSON") documents, the
// same objects as `--json` prints, and their numbers agree with an
// independent reading of the quaternions they carry (the error is the
// angle from the student's to the model's orientation; the elevation and
// the swing are the angle between the thorax's and the humerus's long
// axes). Every wait is for a line or an event, with a deadline that only
// bounds a failure.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "raw_http.hpp"

namespace swingspin::web::test {
namespace {

using nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

/// The binary with stdout to a file and stderr to a pipe we read.
class Program {
 public:
  Program(const std::vector<std::string>& argv, const std::filesystem::path& stdout_path) {
    int p[2];
    if (::pipe(p) != 0) {
      return;
    }
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, 1);
      ::dup2(p[1], 2);
      ::close(p[0]);
      ::close(p[1]);
      ::close(out);
      std::vector<char*> args;
      for (const std::string& a : argv) {
        args.push_back(const_cast<char*>(a.c_str()));
      }
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(p[1]);
    err_ = p[0];
  }
  Program(const Program&) = delete;
  Program& operator=(const Program&) = delete;
  Program(Program&&) = delete;
  Program& operator=(Program&&) = delete;
  ~Program() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (err_ >= 0) {
      ::close(err_);
    }
  }

  /// Standard error until a line matches `re` (its match), or the deadline.
  std::optional<std::smatch> wait_stderr(const std::regex& re, double timeout_s) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      for (std::size_t eol = pending_.find('\n'); eol != std::string::npos;
           eol = pending_.find('\n')) {
        lines_.push_back(pending_.substr(0, eol));
        pending_.erase(0, eol + 1);
        std::smatch m;
        if (std::regex_search(lines_.back(), m, re)) {
          return m;
        }
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        return std::nullopt;
      }
      pollfd fd{err_, POLLIN, 0};
      if (::poll(&fd, 1, static_cast<int>(left.count())) <= 0) {
        continue;
      }
      std::array<char, 4096> buf{};
      const ssize_t n = ::read(err_, buf.data(), buf.size());
      if (n <= 0) {
        return std::nullopt;  // it closed standard error: it ended
      }
      pending_.append(buf.data(), static_cast<std::size_t>(n));
    }
  }

  /// SIGINT, then its exit status (-1 for a signal or none).
  int interrupt_and_wait() {
    ::kill(pid_, SIGINT);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  [[nodiscard]] std::string said() const {
    std::string all;
    for (const std::string& l : lines_) {
      all += l + "\n";
    }
    return all + pending_;
  }

 private:
  pid_t pid_ = -1;
  int err_ = -1;
  bool exited_ = false;
  std::string pending_;
  std::vector<std::string> lines_;
};

/// Every key of an object, nested objects' keys as "outer.inner" (arrays
/// are leaves): the shape of a report.
void collect_keys(const json& j, const std::string& prefix, std::set<std::string>& out) {
  for (const auto& [key, value] : j.items()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    out.insert(name);
    if (value.is_object()) {
      collect_keys(value, name, out);
    }
  }
}

std::set<std::string> keys_of(const json& j) {
  std::set<std::string> out;
  collect_keys(j, "", out);
  return out;
}

/// The angle between two orientations [w, x, y, z]: 2 acos |<p, q>|.
double angle_between_deg(const json& p, const json& q) {
  double dot = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    dot += p[i].get<double>() * q[i].get<double>();
  }
  return 2.0 * std::acos(std::min(1.0, std::fabs(dot))) * 180.0 / kPi;
}

/// The angle between the thorax's Y (up) and the humerus's Y, from the
/// rotation matrix's (Y, Y) entry 1 - 2 (x^2 + z^2).
double long_axis_angle_deg(const json& q) {
  const double x = q[1].get<double>();
  const double z = q[3].get<double>();
  return std::acos(std::clamp(1.0 - 2.0 * (x * x + z * z), -1.0, 1.0)) * 180.0 / kPi;
}

bool is_following_report(const json& j) {
  return j.is_object() && j.value("event", "") == "mirror" && j.value("state", "") == "following" &&
         j.contains("student") && j["student"].is_object() && j["error_deg"].is_number();
}

/// The model's arm at least 10 deg from hanging (its long axis).
bool is_raised_model(const json& j) {
  return is_following_report(j) && long_axis_angle_deg(j["model"]["q_thorax_humerus"]) > 10.0;
}

TEST(MirrorWeb, TheStreamCarriesBothArmsAndTheErrorAsTheJsonDoes) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("swingspin-mirror-web-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path out_path = dir / "stdout.jsonl";
  std::vector<json> streamed;
  int status = -1;
  {
    Program mirror({SWINGSPIN_BIN, "mirror", "--json", "--web", "--web-port", "0"}, out_path);
    const auto url = mirror.wait_stderr(
        std::regex(R"(the browser view is at http://127\.0\.0\.1:([0-9]+)/)"), 60.0);
    ASSERT_TRUE(url) << "mirror --web did not say where its view is:\n" << mirror.said();
    const int port = std::stoi((*url)[1].str());
    EventStreamReader reader(port);
    ASSERT_TRUE(reader.head()) << "no answer on /events";
    ASSERT_EQ(reader.head()->status, 200);
    // Reports while following until five of them show the model raised
    // (the student's circumduction goes round a cone: a model that did not
    // follow would stay hanging, and the deadline would fail the test).
    const auto events = reader.read_until(
        5,
        [](const SseEvent& e) {
          return e.event.empty() && is_raised_model(json::parse(e.data, nullptr, false));
        },
        60.0);
    for (const SseEvent& e : events) {
      if (e.event.empty()) {
        streamed.push_back(json::parse(e.data, nullptr, false));
      }
    }
    status = mirror.interrupt_and_wait();
  }
  EXPECT_EQ(status, 0) << "Ctrl-C ends mirror --web with status 0";

  std::vector<json> following;
  for (const json& j : streamed) {
    ASSERT_FALSE(j.is_discarded()) << "every streamed message is JSON";
    EXPECT_EQ(j.value("schema", 0), 2);
    EXPECT_EQ(j.value("event", ""), "mirror") << j.dump();
    if (is_following_report(j)) {
      following.push_back(j);
    }
  }
  ASSERT_GE(following.size(), 10U) << streamed.size() << " events streamed";

  // The names docs/MIRROR.md gives (its "JSON" section), written out here.
  const std::set<std::string> arm = {"q_thorax_humerus", "isb", "swing_spin"};
  for (const char* name :
       {"schema", "event", "t_s", "state", "hold_reason", "controller", "clamped",
        "clamp_distance_deg", "damped_ik", "error_deg", "lag_s", "age_s", "student", "model"}) {
    EXPECT_TRUE(following[0].contains(name)) << name << " missing from " << following[0].dump();
  }
  for (const std::string& a : arm) {
    EXPECT_TRUE(following[0]["student"].contains(a)) << "student." << a;
    EXPECT_TRUE(following[0]["model"].contains(a)) << "model." << a;
  }
  EXPECT_TRUE(following[0]["model"]["joints_deg"].is_array());
  EXPECT_EQ(following[0]["model"]["joints_deg"].size(), 3U);

  // The numbers against the quaternions they carry.
  for (const json& j : following) {
    const json& qs = j["student"]["q_thorax_humerus"];
    const json& qm = j["model"]["q_thorax_humerus"];
    ASSERT_EQ(qs.size(), 4U);
    ASSERT_EQ(qm.size(), 4U);
    EXPECT_NEAR(angle_between_deg(qs, qm), j["error_deg"].get<double>(), 1e-6)
        << "error_deg is the angle from the student's orientation to the model's: " << j.dump();
    for (const char* which : {"student", "model"}) {
      const json& a = j[which];
      const double axis_deg = long_axis_angle_deg(a["q_thorax_humerus"]);
      EXPECT_NEAR(std::fabs(a["isb"]["elevation_deg"].get<double>()), axis_deg, 1e-6) << which;
      EXPECT_NEAR(a["swing_spin"]["swing_deg"].get<double>(), axis_deg, 1e-6) << which;
    }
  }
  const auto raised = std::count_if(following.begin(), following.end(), is_raised_model);
  EXPECT_GE(raised, 5) << "the model follows the student's arm up (" << following.size()
                       << " reports while following)";

  // The same objects as --json prints: every stdout report has the shape of
  // the streamed ones (the one encoder), state for state.
  std::ifstream in(out_path);
  std::string line;
  std::vector<json> printed;
  while (std::getline(in, line)) {
    json j = json::parse(line, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << "stdout line is JSON: " << line;
    if (is_following_report(j)) {
      printed.push_back(std::move(j));
    }
  }
  ASSERT_FALSE(printed.empty()) << "mirror --json printed no report while following";
  const std::set<std::string> shape = keys_of(following[0]);
  for (const json& j : printed) {
    EXPECT_EQ(keys_of(j), shape) << j.dump();
  }
  for (const json& j : following) {
    EXPECT_EQ(keys_of(j), shape) << j.dump();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace swingspin::web::test
