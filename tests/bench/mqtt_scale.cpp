// swingspin_mqtt_scale: N stations (swingspin::mqtt::Station, what
// `readout --mqtt --station` publishes with) in one process, each
// publishing a readout sample at RATE Hz and a numbered event (QoS 1) every
// second, into the broker on 127.0.0.1:PORT, for SECONDS of wall time. The
// measurement around it (the broker, a `swingspin view` and a recorder
// subscribed, the latency and the losses) is tools/mqtt-scale's; this
// program prints what it published and the CPU it used, one JSON object.
//
//   swingspin_mqtt_scale PORT STATIONS RATE_HZ SECONDS SAMPLE_JSON_FILE
//
// Each sample is the file's object (a `readout --json` line: the encoder's
// fields and size) with t_s, the arm's pose (a turn about the thorax's Y
// axis, one per 4 s) and "bench_sent_ns" (CLOCK_REALTIME when it was made,
// for the recorder's latency) set.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "swingspin/mqtt/station.hpp"

namespace {

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr,
                 "usage: swingspin_mqtt_scale PORT STATIONS RATE_HZ SECONDS SAMPLE_JSON_FILE\n");
    return 2;
  }
  const int port = std::stoi(argv[1]);
  const int stations = std::stoi(argv[2]);
  const double rate_hz = std::stod(argv[3]);
  const double seconds = std::stod(argv[4]);
  std::ifstream in(argv[5]);
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json templ = nlohmann::json::parse(text.str(), nullptr, false);
  if (!in || templ.is_discarded() || !templ.is_object() || stations < 1 || rate_hz <= 0.0 ||
      seconds <= 0.0) {
    std::fprintf(stderr, "swingspin_mqtt_scale: bad arguments or sample file\n");
    return 2;
  }

  std::vector<std::unique_ptr<swingspin::mqtt::Station>> all;
  for (int i = 0; i < stations; ++i) {
    swingspin::mqtt::StationOptions o;
    o.broker.host = "127.0.0.1";
    o.broker.port = port;
    o.station = "bench" + std::to_string(i);
    o.info = {{"command", "bench"}, {"rate_hz", rate_hz}, {"source", "swingspin_mqtt_scale"}};
    auto s = swingspin::mqtt::Station::connect(o);
    if (!s || !(*s)->stats().connected) {
      std::fprintf(stderr, "swingspin_mqtt_scale: station %d did not connect: %s\n", i,
                   s ? (*s)->warning().c_str() : s.error().message.c_str());
      return 1;
    }
    all.push_back(std::move(s).value());
  }

  const double cpu0 = cpu_s();
  const auto start = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  const auto ticks = static_cast<long>(std::llround(seconds * rate_hz));
  const long ticks_per_event = std::max(1L, std::lround(rate_hz));
  long events = 0;
  for (long k = 0; k < ticks; ++k) {
    std::this_thread::sleep_until(
        start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * k));
    const double t_s = static_cast<double>(k) / rate_hz;
    const double half = 0.5 * (2.0 * M_PI * t_s / 4.0);
    for (auto& s : all) {
      nlohmann::json j = templ;
      j["t_s"] = t_s;
      j["q_thorax_humerus"] = {std::cos(half), 0.0, std::sin(half), 0.0};
      j["bench_sent_ns"] = realtime_ns();
      s->publish_sample(std::move(j), t_s);
      if (k % ticks_per_event == 0) {
        s->publish_event({{"event", "bench"}, {"seq", k / ticks_per_event}, {"t_s", t_s}});
      }
    }
    if (k % ticks_per_event == 0) {
      ++events;
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  bool drained = true;
  for (auto& s : all) {
    drained = s->drain(10.0) && drained;
  }
  const double cpu = cpu_s() - cpu0;
  std::uint64_t offered = 0;
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
  std::uint64_t acked = 0;
  for (auto& s : all) {
    const auto st = s->stats();
    offered += st.samples_offered;
    sent += st.samples_sent;
    dropped += st.samples_dropped;
    acked += st.events_sent;
  }
  const nlohmann::json out = {{"stations", stations},
                              {"rate_hz", rate_hz},
                              {"wall_s", wall_s},
                              {"samples_offered", offered},
                              {"samples_sent", sent},
                              {"samples_dropped", dropped},
                              {"events_published", events * stations},
                              {"events_acknowledged", acked},
                              {"drained", drained},
                              {"cpu_s", cpu}};
  std::cout << out.dump() << "\n";
  return 0;
}
