// The readout command's options as CLI11 parses a command line, for the
// readout app's tests (no process, no sensor).
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "readout_cmd.hpp"

namespace swingspin::app::test {

struct Parsed {
  bool ok = false;
  ReadoutOptions options;
};

/// `swingspin readout ARGS...` parsed into ReadoutOptions; ok false when
/// CLI11 refuses the line.
inline Parsed parse_readout(const std::vector<std::string>& args) {
  CLI::App app;
  Parsed p;
  add_readout_command(app, p.options);
  std::vector<const char*> argv{"swingspin", "readout"};
  for (const std::string& a : args) {
    argv.push_back(a.c_str());
  }
  try {
    app.parse(static_cast<int>(argv.size()), const_cast<char**>(argv.data()));  // NOLINT
    p.ok = true;
  } catch (const CLI::ParseError&) {
    p.ok = false;
  }
  return p;
}

}  // namespace swingspin::app::test
