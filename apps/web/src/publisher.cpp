#include "swingspin/web/publisher.hpp"

#include <chrono>
#include <utility>

namespace swingspin::web {
namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

WebPublisher::WebPublisher(WebView* view, double max_hz, const Clock* clock)
    : view_(view), min_period_s_(1.0 / max_hz), clock_(clock) {}

double WebPublisher::now_s() const {
  return clock_ != nullptr ? clock_->now_s() : wall_s();
}

void WebPublisher::send(nlohmann::json sample, double now_s) {
  view_->publish(sample);
  last_sent_wall_s_ = now_s;
  last_ = std::move(sample);
}

void WebPublisher::offer(nlohmann::json sample) {
  if (view_ == nullptr) {
    return;
  }
  const double now = now_s();
  if (now - last_sent_wall_s_ >= min_period_s_) {
    pending_.reset();
    send(std::move(sample), now);
  } else {
    pending_ = std::move(sample);
  }
}

void WebPublisher::idle(bool stale) {
  if (view_ == nullptr) {
    return;
  }
  const double now = now_s();
  if (pending_ && now - last_sent_wall_s_ >= min_period_s_) {
    nlohmann::json s = std::move(*pending_);
    pending_.reset();
    send(std::move(s), now);
  } else if (stale && !pending_ && last_ && now - last_sent_wall_s_ >= 0.5) {
    nlohmann::json held = *last_;
    held["stale"] = true;
    send(std::move(held), now);
  }
}

void WebPublisher::flush() {
  if (view_ == nullptr || !pending_) {
    return;
  }
  nlohmann::json s = std::move(*pending_);
  pending_.reset();
  send(std::move(s), now_s());
}

}  // namespace swingspin::web
