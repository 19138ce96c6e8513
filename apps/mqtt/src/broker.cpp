#include "swingspin/mqtt/broker.hpp"

#include <cctype>
#include <charconv>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace swingspin::mqtt {
namespace {

Error usage(std::string message) {
  return Error{ErrorCode::out_of_range, std::move(message)};  // "--option ...": a usage error
}

}  // namespace

std::string BrokerAddress::url() const {
  const bool v6 = host.find(':') != std::string::npos;
  return std::string(tls ? "mqtts://" : "mqtt://") + (v6 ? "[" + host + "]" : host) + ":" +
         std::to_string(port);
}

Result<BrokerAddress> parse_broker_url(std::string_view url) {
  const std::string given(url);
  BrokerAddress a;
  std::string_view rest;
  if (url.substr(0, 7) == "mqtt://") {
    rest = url.substr(7);
  } else if (url.substr(0, 8) == "mqtts://") {
    a.tls = true;
    a.port = 8883;
    rest = url.substr(8);
  } else {
    return usage("--mqtt " + given +
                 ": must start with mqtt:// or mqtts:// (e.g. mqtt://localhost:1883)");
  }
  if (!rest.empty() && rest.back() == '/') {
    rest.remove_suffix(1);
  }
  if (rest.find('/') != std::string_view::npos || rest.find('@') != std::string_view::npos) {
    return usage("--mqtt " + given +
                 ": only a host and a port (user and password go in --mqtt-credentials FILE or " +
                 kUsernameVariable + "/" + kPasswordVariable + ")");
  }
  std::string_view port_text;
  if (!rest.empty() && rest.front() == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) {
      return usage("--mqtt " + given + ": an IPv6 address needs its closing ]");
    }
    a.host = std::string(rest.substr(1, close - 1));
    rest.remove_prefix(close + 1);
    if (!rest.empty()) {
      if (rest.front() != ':') {
        return usage("--mqtt " + given + ": expected :PORT after the address");
      }
      port_text = rest.substr(1);
    }
  } else {
    const std::size_t colon = rest.rfind(':');
    a.host = std::string(rest.substr(0, colon));
    if (colon != std::string_view::npos) {
      port_text = rest.substr(colon + 1);
    }
  }
  if (a.host.empty()) {
    return usage("--mqtt " + given + ": no host (e.g. mqtt://localhost:1883)");
  }
  for (const char c : a.host) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) == 0 && c != '.' && c != '-' && c != '_' && c != ':') {
      return usage("--mqtt " + given + ": the host has a character a host name cannot have");
    }
  }
  if (!port_text.empty() || (rest.size() > 0 && rest.back() == ':')) {
    int port = 0;
    const auto [end, ec] =
        std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
    if (port_text.empty() || ec != std::errc() || end != port_text.data() + port_text.size() ||
        port < 1 || port > 65535) {
      return usage("--mqtt " + given + ": the port must be a number from 1 to 65535");
    }
    a.port = port;
  }
  return a;
}

Result<std::optional<Credentials>> read_credentials(const std::string& file) {
  if (file.empty()) {
    const char* user = std::getenv(kUsernameVariable);
    if (user == nullptr || *user == '\0') {
      return std::optional<Credentials>();
    }
    const char* password = std::getenv(kPasswordVariable);
    return std::optional<Credentials>(Credentials{user, password != nullptr ? password : ""});
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    return Error{ErrorCode::io, "--mqtt-credentials " + file + ": cannot be read"};
  }
  std::ostringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  if (s.size() > 4096) {
    return usage("--mqtt-credentials " + file +
                 ": over 4 KiB; it must hold two lines, the user name and the password");
  }
  std::vector<std::string> lines;
  std::istringstream ls(s);
  for (std::string line; std::getline(ls, line);) {
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    lines.push_back(line);
  }
  while (!lines.empty() && lines.back().empty()) {
    lines.pop_back();
  }
  if (lines.size() != 2 || lines[0].empty()) {
    return usage("--mqtt-credentials " + file + ": must hold two lines, the user name and the " +
                 "password (it has " + std::to_string(lines.size()) + ")");
  }
  return std::optional<Credentials>(Credentials{lines[0], lines[1]});
}

Status check_station_name(std::string_view name, std::string_view option) {
  const std::string o(option);
  if (name.empty() || name.size() > 64) {
    return usage(o + " '" + std::string(name.substr(0, 80)) +
                 "': a station's name has 1 to 64 characters");
  }
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) == 0 && c != '_' && c != '-') {
      return usage(o + " '" + std::string(name) +
                   "': a station's name has only letters, digits, '_' and '-' (it is one level "
                   "of the topic swingspin/<station>/...)");
    }
  }
  return {};
}

std::string station_topic(std::string_view station, std::string_view leaf) {
  return "swingspin/" + std::string(station) + "/" + std::string(leaf);
}

}  // namespace swingspin::mqtt
