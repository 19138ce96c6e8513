#include "readout_loop.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <optional>
#include <string_view>
#include <vector>

#include "readout_view.hpp"
#include "swingspin/core/angles.hpp"
#include "swingspin/drivers/rt_loop.hpp"
#include "swingspin/rig/readout.hpp"
#include "swingspin/rig/text.hpp"

namespace swingspin::app {
namespace {

volatile std::sig_atomic_t g_stop = 0;  // NOLINT: set by the signal handler

extern "C" void on_readout_stop(int /*signal*/) {
  g_stop = 1;
}

constexpr std::string_view kHideCursor = "\x1b[?25l";
constexpr std::string_view kShowCursor = "\x1b[?25h";
constexpr std::string_view kClearScreen = "\x1b[2J";

/// Writes all of `text` to the file descriptor (one write() normally; more
/// only if the terminal takes it in parts). False on an error (EPIPE, ...).
bool write_all(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      return false;
    }
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

/// Hides the cursor while a frame display runs; shows it again however the
/// loop ends.
class TerminalGuard {
 public:
  TerminalGuard(std::FILE* out, bool active) : out_(out), active_(active) {
    if (active_) {
      std::fflush(out_);
      std::string s(kHideCursor);
      s += kClearScreen;
      (void)write_all(fileno(out_), s);
    }
  }
  TerminalGuard(const TerminalGuard&) = delete;
  TerminalGuard& operator=(const TerminalGuard&) = delete;
  TerminalGuard(TerminalGuard&&) = delete;
  TerminalGuard& operator=(TerminalGuard&&) = delete;
  ~TerminalGuard() {
    if (active_) {
      (void)write_all(fileno(out_), kShowCursor);
    }
  }

 private:
  std::FILE* out_;
  bool active_;
};

/// Writes to a file descriptor; after a failed write (the reader went
/// away) it writes nothing more and the loop ends.
class Output {
 public:
  explicit Output(std::FILE* out) : fd_(fileno(out)) {}
  void emit(std::string_view text) {
    if (!failed_ && !write_all(fd_, text)) {
      failed_ = true;
    }
  }
  [[nodiscard]] bool failed() const noexcept { return failed_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  int fd_;
  bool failed_ = false;
};

/// One JSON object per sample (schema 2), flushed at once.
class JsonLinesSink final : public rig::SampleSink {
 public:
  JsonLinesSink(Output& out, const rig::SampleSource& source) : out_(out), source_(source) {}
  Status on_sample(const rig::SourceSample& s, const AnatomicalReadout& r,
                   const rig::SourceStatus& status) override {
    std::string line = rig::sample_json(s, r, status, source_.kind(), source_.description()).dump();
    line += '\n';
    out_.emit(line);
    return {};
  }
  bool on_iteration(const rig::LoopIteration& /*iteration*/) override { return !out_.failed(); }

 private:
  Output& out_;
  const rig::SampleSource& source_;
};

/// The newest sample and readout, for the frame and the text line.
class ViewSink : public rig::SampleSink {
 public:
  explicit ViewSink(FrameView& view) : view_(view) {}
  Status on_sample(const rig::SourceSample& s, const AnatomicalReadout& r,
                   const rig::SourceStatus& /*status*/) override {
    view_.sample = s;
    view_.readout = r;
    return {};
  }

 protected:
  FrameView& view_;
};

/// The terminal frame, at its rate (frames missed are not made up), and at
/// the end.
class FrameSink final : public ViewSink {
 public:
  FrameSink(FrameView& view, Output& out, const LoopConfig& config, double wall0_s)
      : ViewSink(view),
        out_(out),
        config_(config),
        frame_period_s_(1.0 / std::clamp(config.rate_hz, 1.0, 1000.0)),
        next_frame_s_(wall0_s) {}
  bool on_iteration(const rig::LoopIteration& it) override {
    view_.status = it.status;
    if (it.wall_s >= next_frame_s_ || it.last) {
      view_.display_hz = frame_rate_.rate_hz(wall_.now_s());
      view_.rate_hz = it.rate_hz;
      view_.samples = it.samples;
      if (config_.recorder != nullptr) {
        view_.recording =
            rig::format("%s: %llu rows", config_.recorder->path().c_str(),
                        static_cast<unsigned long long>(config_.recorder->rows_written()));
      }
      // The terminal's size each frame: a resized window is followed.
      const TerminalSize size = terminal_size(out_.fd());
      view_.columns = size.columns;
      view_.rows = size.rows;
      out_.emit(render_frame(view_));
      ++frames_;
      frame_rate_.add(wall_.now_s());
      next_frame_s_ += frame_period_s_;
      if (next_frame_s_ < it.wall_s) {
        next_frame_s_ = it.wall_s + frame_period_s_;
      }
    }
    return !out_.failed();
  }
  [[nodiscard]] double wake_by_wall_s() const override { return next_frame_s_; }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_; }

 private:
  Output& out_;
  const LoopConfig& config_;
  drivers::SystemClock wall_;
  rig::RateMeter frame_rate_;
  double frame_period_s_;
  double next_frame_s_;
  std::uint64_t frames_ = 0;
};

/// One text line per second of the source's clock, and at the end.
class LineSink final : public ViewSink {
 public:
  LineSink(FrameView& view, Output& out) : ViewSink(view), out_(out) {}
  bool on_iteration(const rig::LoopIteration& it) override {
    view_.status = it.status;
    const double now = it.status.now_s;
    if (!next_line_s_) {
      next_line_s_ = now;
    }
    if (now >= *next_line_s_ || it.last) {
      view_.rate_hz = it.rate_hz;
      out_.emit(render_line(view_));
      *next_line_s_ += 1.0;
      if (*next_line_s_ <= now) {
        *next_line_s_ = now + 1.0;
      }
    }
    return !out_.failed();
  }

 private:
  Output& out_;
  std::optional<double> next_line_s_;
};

/// The browser view: every sample offered (the newest wins), the last one
/// repeated, marked stale, while the sensor is stale or faulted.
class WebSink final : public rig::SampleSink {
 public:
  WebSink(web::WebPublisher& publisher, const rig::SampleSource& source)
      : publisher_(publisher), source_(source) {}
  Status on_sample(const rig::SourceSample& s, const AnatomicalReadout& r,
                   const rig::SourceStatus& status) override {
    publisher_.offer(rig::sample_json(s, r, status, source_.kind(), source_.description()));
    return {};
  }
  bool on_iteration(const rig::LoopIteration& it) override {
    publisher_.idle(it.status.stale || it.status.fault != DeviceFault::none);
    return true;
  }

 private:
  web::WebPublisher& publisher_;
  const rig::SampleSource& source_;
};

}  // namespace

void install_readout_signals() {
  g_stop = 0;
  install_stop_signals(on_readout_stop);
}

void install_stop_signals(void (*on_stop)(int)) {
  struct sigaction action {};
  action.sa_handler = on_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;  // NOLINT(cppcoreguidelines-pro-type-cstyle-cast)
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, nullptr);
}

bool readout_stop_requested() noexcept {
  return g_stop != 0;
}

void print_summary(const char* command, const DisplayResult& r, std::FILE* to,
                   const readout_io::RecordingWriter* recorder) {
  std::fprintf(to, "swingspin %s: %llu samples over %.2f s of sensor time", command,
               static_cast<unsigned long long>(r.samples), r.source_s);
  if (r.samples > 1 && r.source_s > 0.0) {
    std::fprintf(to, " (%.1f Hz)", static_cast<double>(r.samples - 1) / r.source_s);
  }
  if (r.frames > 0 && r.wall_s > 0.0) {
    std::fprintf(to, "; display %.1f Hz (%llu frames in %.2f s)",
                 static_cast<double>(r.frames) / r.wall_s,
                 static_cast<unsigned long long>(r.frames), r.wall_s);
  }
  std::fprintf(to, "%s\n", r.interrupted ? "; stopped" : "");
  if (r.truth_samples > 0) {
    std::fprintf(to, "  readout vs the simulated rig's pose: rms %.3f deg, max %.3f deg\n",
                 rad_to_deg(r.truth_rms_rad), rad_to_deg(r.truth_max_rad));
  }
  if (r.recorded_max_diff_rad) {
    std::fprintf(to, "  recomputed angles vs the recorded ones: max difference %.2g deg\n",
                 rad_to_deg(*r.recorded_max_diff_rad));
  }
  if (recorder != nullptr) {
    std::fprintf(to, "  recorded %llu rows to %s\n",
                 static_cast<unsigned long long>(recorder->rows_written()),
                 recorder->path().c_str());
  }
  std::fflush(to);
}

Result<DisplayResult> run_display_loop(rig::SampleSource& source, ReadoutPipeline& pipeline,
                                       const LoopConfig& config, std::FILE* out) {
  drivers::SystemClock wall;
  const bool frames = config.tty && !config.json;
  TerminalGuard guard(out, frames);
  Output output(out);
  FrameView view;
  view.command = config.command;
  view.source = source.description();
  view.calibration = config.calibration_text;
  view.calibrated = pipeline.calibrated();
  view.nominal_rate_hz = source.nominal_rate_hz();
  view.web_url = config.web_url;

  std::optional<JsonLinesSink> json;
  std::optional<FrameSink> frame;
  std::optional<LineSink> line;
  std::optional<rig::RecordingSink> recording;
  std::optional<WebSink> web;
  std::vector<rig::SampleSink*> sinks;
  if (config.json) {
    sinks.push_back(&json.emplace(output, source));
  } else if (frames) {
    sinks.push_back(&frame.emplace(view, output, config, wall.now_s()));
  } else {
    sinks.push_back(&line.emplace(view, output));
  }
  if (config.recorder != nullptr) {
    sinks.push_back(&recording.emplace(*config.recorder));
  }
  if (config.web != nullptr) {
    sinks.push_back(&web.emplace(*config.web, source));
  }
  sinks.insert(sinks.end(), config.extra_sinks.begin(), config.extra_sinks.end());
  rig::LoopOptions options;
  options.duration_s = config.duration_s;
  options.stop_requested = [] { return readout_stop_requested(); };
  auto result = rig::run_sample_loop(source, pipeline, options, sinks);
  if (!result) {
    return result.error();
  }
  DisplayResult r;
  static_cast<rig::LoopResult&>(r) = *result;
  r.frames = frame ? frame->frames() : 0;
  return r;
}

}  // namespace swingspin::app
