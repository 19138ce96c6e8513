#include "view_cmd.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "readout_loop.hpp"
#include "swingspin/mqtt/class_watch.hpp"
#include "swingspin/web/web_view.hpp"

namespace swingspin::app {
namespace {

volatile std::sig_atomic_t g_view_stop = 0;  // NOLINT: set by the signal handler

extern "C" void on_view_stop(int /*signal*/) {
  g_view_stop = 1;
}

void install_view_signals() {
  g_view_stop = 0;
  install_stop_signals(on_view_stop);
}

// The page gets each station's newest sample at most this often.
constexpr std::chrono::milliseconds kPageTick{50};
constexpr std::chrono::seconds kRosterPeriod{1};

int fail(const std::string& message, int code) {
  std::fprintf(stderr, "swingspin view: %s\n", message.c_str());
  return code;
}

/// The whole ms under which `fraction` of the timed samples arrived (the
/// upper edge of its 1 ms bin).
double percentile_ms(const mqtt::RosterStats& s, double fraction) {
  if (s.transit_count == 0) {
    return 0.0;
  }
  const auto want = static_cast<std::uint64_t>(fraction * static_cast<double>(s.transit_count));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < s.transit_ms_histogram.size(); ++i) {
    seen += s.transit_ms_histogram[i];
    if (seen > want) {
      return static_cast<double>(i + 1);
    }
  }
  return static_cast<double>(s.transit_ms_histogram.size());
}

}  // namespace

Result<std::vector<std::string>> parse_station_list(const std::string& text) {
  std::vector<std::string> out;
  if (text == "+") {
    return out;
  }
  std::size_t from = 0;
  while (from <= text.size()) {
    const std::size_t comma = std::min(text.find(',', from), text.size());
    const std::string name = text.substr(from, comma - from);
    if (Status st = mqtt::check_station_name(name, "--stations"); !st) {
      return Error{ErrorCode::out_of_range,
                   st.error().message + " (--stations takes 'a,b,c' or '+' for every station)"};
    }
    if (std::find(out.begin(), out.end(), name) == out.end()) {
      out.push_back(name);
    }
    from = comma + 1;
  }
  return out;
}

CLI::App* add_view_command(CLI::App& app, ViewCmdOptions& o) {
  CLI::App* sub = app.add_subcommand(
      "view",
      "The class view: every station on an MQTT broker in one browser page, a small 3D arm "
      "and the ISB angles per station (click one to see it large); stale and offline "
      "stations marked. It only shows: nothing it receives moves anything.");
  sub->add_option("--mqtt", o.mqtt.url, "The broker: mqtt://HOST[:PORT] or mqtts://HOST[:PORT]")
      ->required();
  sub->add_option("--stations", o.stations,
                  "The stations to show: 'a,b,c', or '+' for every station on the broker")
      ->capture_default_str();
  sub->add_option("--mqtt-credentials", o.mqtt.credentials_file,
                  "File of two lines, the broker's user name and password (else "
                  "SWINGSPIN_MQTT_USERNAME and SWINGSPIN_MQTT_PASSWORD)");
  sub->add_option("--mqtt-ca", o.mqtt.ca_file,
                  "mqtts: the CA certificate that signed the broker's (default: the system's)");
  sub->add_option("--web-port", o.web.port, "The page's port (0: any free port)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  sub->add_option("--web-address", o.web.address,
                  "Address to listen on; anything but the loopback needs --web-allow-remote")
      ->capture_default_str();
  sub->add_flag("--web-allow-remote", o.web.allow_remote,
                "Let other computers open the page (it is read-only)");
  sub->add_option("--duration", o.duration_s, "Stop after this many seconds (0: at Ctrl-C)")
      ->check(CLI::Range(0.0, 1e7));
  sub->footer(
      "The page is at the URL printed on start. Each card: the station's arm and ISB angles "
      "(plane of elevation, elevation, axial rotation, deg); marked stale when no sample came "
      "for three of its periods plus 0.1 s, offline when its status says so (its last will). "
      "See docs/MQTT.md.");
  return sub;
}

int run_view(const ViewCmdOptions& o) {
  auto stations = parse_station_list(o.stations);
  if (!stations) {
    return fail(stations.error().message, 2);
  }
  auto login = broker_login(o.mqtt);
  if (!login) {
    return fail(login.error().message, 2);
  }
  WebOptions web = o.web;
  web.enabled = true;
  web::WebViewOptions wo;
  wo.address = web.address;
  wo.port = web.port;
  wo.allow_remote = web.allow_remote;
  wo.home_page = "/class.html";
  // A class's worth of stations, each a sample per page tick, plus the
  // states and events: a second of them per page.
  wo.queue_capacity = 4096;
  auto view = web::WebView::start(wo);
  if (!view) {
    return fail("the page (--web-address " + web.address + " --web-port " +
                    std::to_string(web.port) + "): " + view.error().message,
                view.error().code == ErrorCode::out_of_range ? 2 : 1);
  }
  mqtt::ClassWatchOptions co;
  co.broker = login->broker;
  co.credentials = login->credentials;
  co.ca_file = login->ca_file;
  co.stations = *stations;
  auto watch = mqtt::ClassWatch::start(co);
  if (!watch) {
    return fail(watch.error().message, watch.error().code == ErrorCode::out_of_range ? 2 : 1);
  }
  install_view_signals();
  std::fprintf(stderr, "swingspin view: %s on %s; the class view at %s\n",
               stations->empty() ? "every station" : o.stations.c_str(),
               login->broker.url().c_str(), (*view)->url().c_str());

  const auto started = std::chrono::steady_clock::now();
  auto next_roster = started;
  std::vector<nlohmann::json> batch;
  while (g_view_stop == 0) {
    const auto now = std::chrono::steady_clock::now();
    if (o.duration_s > 0.0 && now - started >= std::chrono::duration<double>(o.duration_s)) {
      break;
    }
    batch.clear();
    (*watch)->collect(batch);
    for (const nlohmann::json& m : batch) {
      (*view)->publish(m);
    }
    if (now >= next_roster) {
      (*view)->publish((*watch)->roster_json());
      next_roster = now + kRosterPeriod;
    }
    std::this_thread::sleep_for(kPageTick);
  }
  const mqtt::RosterStats s = (*watch)->stats();
  const nlohmann::json roster = (*watch)->roster_json();
  std::fprintf(stderr,
               "swingspin view: %zu stations, %llu messages received, %llu shown, %llu rejected, "
               "%llu ignored, %llu beyond the station limit; sample transit median under %.0f ms, "
               "p99 under %.0f ms (%llu samples timed, 1 ms bins)\n",
               roster["stations"].size(), static_cast<unsigned long long>(s.received),
               static_cast<unsigned long long>(s.accepted),
               static_cast<unsigned long long>(s.rejected),
               static_cast<unsigned long long>(s.ignored),
               static_cast<unsigned long long>(s.overflow), percentile_ms(s, 0.5),
               percentile_ms(s, 0.99), static_cast<unsigned long long>(s.transit_count));
  return 0;
}

}  // namespace swingspin::app
