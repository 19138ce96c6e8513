// Hands readout samples (swingspin/json/sample_json.hpp), or any other JSON
// event the page reads (a mirror's report), to a browser view
// at most max_hz times a wall-clock second: a sensor at 100 Hz and a control
// loop at 1 kHz both become a smooth page without flooding it. The newest
// sample always wins: one held back is sent by the next offer(), idle() or
// flush(), so the page ends where the arm stopped. While the producer says
// its sensor is stale, idle() sends the last sample again, marked stale
// ("stale": true), twice a second.
//
// Time is a Clock's (core/seams.hpp): the wall clock by default, a test's
// own clock when given, so that pacing is checked without sleeping.
//
// Threading: one producer thread (setup and reporting code: it allocates,
// and WebView::publish locks); never the control tick.
#pragma once

#include <optional>

#include <nlohmann/json.hpp>

#include "swingspin/core/seams.hpp"
#include "swingspin/web/web_view.hpp"

namespace swingspin::web {

class WebPublisher {
 public:
  /// `view` may be null: then every call does nothing (active() is false).
  /// `clock` (null: a monotonic wall clock) must outlive the publisher.
  explicit WebPublisher(WebView* view, double max_hz = 60.0, const Clock* clock = nullptr);

  /// Offers a sample; sent now when the last one sent is 1/max_hz old,
  /// else kept as the pending one (replacing an older pending one).
  void offer(nlohmann::json sample);
  /// Between samples (the producer's loop): sends a held-back sample when
  /// it is due, and the last one again, marked stale, while `stale`.
  void idle(bool stale);
  /// Sends the pending sample, if any.
  void flush();
  [[nodiscard]] bool active() const noexcept { return view_ != nullptr; }

 private:
  void send(nlohmann::json sample, double now_s);
  [[nodiscard]] double now_s() const;

  WebView* view_;
  double min_period_s_;
  const Clock* clock_;
  double last_sent_wall_s_ = -1e300;
  std::optional<nlohmann::json> pending_;
  std::optional<nlohmann::json> last_;
};

}  // namespace swingspin::web
