// The BNO055 calibration profile as a text file (swingspin's format 1; the
// profile's registers are datasheet BST-BNO055-DS000 section 3.6.4).
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include "swingspin/drivers/bno055.hpp"

namespace swingspin::drivers::bno055 {
namespace {

constexpr std::string_view kFormatLine = "format bno055-calibration-1";
// A profile file is about 300 bytes; a file larger than this is not one and
// is refused unread (a path to a log or a device by mistake).
constexpr std::size_t kMaxFileBytes = std::size_t{64} << 10U;

struct Key {
  std::string_view name;
  std::size_t count;
};
constexpr std::array<Key, 5> kKeys{{{"acc_offset", 3},
                                    {"mag_offset", 3},
                                    {"gyr_offset", 3},
                                    {"acc_radius", 1},
                                    {"mag_radius", 1}}};

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) {
      ++i;
    }
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') {
      ++i;
    }
    if (i > start) {
      words.push_back(line.substr(start, i - start));
    }
  }
  return words;
}

std::string values_line(std::string_view key, std::span<const std::int16_t> values) {
  std::string s(key);
  for (const std::int16_t v : values) {
    s += ' ';
    s += std::to_string(v);
  }
  s += '\n';
  return s;
}

}  // namespace

std::string format_calibration_file(const CalibrationProfile& p,
                                    const std::optional<CalibrationStatus>& status_at_save) {
  std::string s =
      "# BNO055 calibration profile: registers 0x55..0x6A (datasheet BST-BNO055-DS000\n"
      "# section 3.6.4), raw signed 16-bit values; restore in CONFIG mode.\n";
  if (status_at_save) {
    s += "# CALIB_STAT at save: sys " + std::to_string(status_at_save->sys) + " gyr " +
         std::to_string(status_at_save->gyr) + " acc " + std::to_string(status_at_save->acc) +
         " mag " + std::to_string(status_at_save->mag) + "\n";
  }
  s += std::string(kFormatLine) + "\n";
  s += values_line("acc_offset", p.acc_offset);
  s += values_line("mag_offset", p.mag_offset);
  s += values_line("gyr_offset", p.gyr_offset);
  s += values_line("acc_radius", std::span<const std::int16_t>(&p.acc_radius, 1));
  s += values_line("mag_radius", std::span<const std::int16_t>(&p.mag_radius, 1));
  return s;
}

Result<CalibrationProfile> parse_calibration_file(std::string_view text, std::string_view name) {
  const std::string where(name);
  const auto fail = [&](std::size_t line, const std::string& what) {
    return Error{ErrorCode::parse, where + " line " + std::to_string(line) + ": " + what};
  };
  CalibrationProfile p;
  std::array<std::size_t, kKeys.size()> seen_at{};  // line of each key, 0: not yet
  bool format_seen = false;
  std::size_t line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) {
      end = text.size();
    }
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    const std::vector<std::string_view> words = words_of(line);
    if (words.empty() || words[0].front() == '#') {
      continue;
    }
    if (!format_seen) {
      if (words.size() != 2 || words[0] != "format" || words[1] != "bno055-calibration-1") {
        return fail(line_no, "expected '" + std::string(kFormatLine) +
                                 "' before any data (is this a BNO055 calibration file?)");
      }
      format_seen = true;
      continue;
    }
    std::size_t k = 0;
    while (k < kKeys.size() && kKeys[k].name != words[0]) {
      ++k;
    }
    if (k == kKeys.size()) {
      return fail(line_no, "unknown key '" + std::string(words[0]) +
                               "' (expected acc_offset, mag_offset, gyr_offset, acc_radius, "
                               "mag_radius)");
    }
    if (seen_at[k] != 0) {
      return fail(line_no, std::string(words[0]) + " given again (first on line " +
                               std::to_string(seen_at[k]) + ")");
    }
    seen_at[k] = line_no;
    if (words.size() - 1 != kKeys[k].count) {
      return fail(line_no, std::string(words[0]) + " needs " + std::to_string(kKeys[k].count) +
                               " integer(s), got " + std::to_string(words.size() - 1));
    }
    std::array<std::int16_t, 3> values{};
    for (std::size_t i = 0; i < kKeys[k].count; ++i) {
      const std::string_view w = words[i + 1];
      long v = 0;
      const auto [ptr, ec] = std::from_chars(w.data(), w.data() + w.size(), v);
      if (ec == std::errc::result_out_of_range ||
          (ec == std::errc() && ptr == w.data() + w.size() &&
           (v < std::numeric_limits<std::int16_t>::min() ||
            v > std::numeric_limits<std::int16_t>::max()))) {
        return fail(line_no, std::string(words[0]) + " value " + std::to_string(i + 1) + " (" +
                                 std::string(w) + ") is outside the signed 16-bit range");
      }
      if (ec != std::errc() || ptr != w.data() + w.size()) {
        return fail(line_no, std::string(words[0]) + " value " + std::to_string(i + 1) + " ('" +
                                 std::string(w) + "') is not an integer");
      }
      values[i] = static_cast<std::int16_t>(v);
    }
    switch (k) {
      case 0:
        p.acc_offset = values;
        break;
      case 1:
        p.mag_offset = values;
        break;
      case 2:
        p.gyr_offset = values;
        break;
      case 3:
        p.acc_radius = values[0];
        break;
      default:
        p.mag_radius = values[0];
        break;
    }
  }
  if (!format_seen) {
    return Error{ErrorCode::parse, where + ": empty (no '" + std::string(kFormatLine) + "' line)"};
  }
  std::string missing;
  for (std::size_t k = 0; k < kKeys.size(); ++k) {
    if (seen_at[k] == 0) {
      missing += (missing.empty() ? "" : ", ") + std::string(kKeys[k].name);
    }
  }
  if (!missing.empty()) {
    return Error{ErrorCode::parse, where + ": missing " + missing};
  }
  return p;
}

Result<CalibrationProfile> load_calibration_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{ErrorCode::io,
                 "cannot open calibration file " + path.string() + ": " + std::strerror(errno)};
  }
  std::string text(kMaxFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) {
    return Error{ErrorCode::io, "cannot read calibration file " + path.string()};
  }
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxFileBytes) {
    return Error{ErrorCode::out_of_range, "calibration file " + path.string() + " is larger than " +
                                              std::to_string(kMaxFileBytes) +
                                              " bytes: not a BNO055 calibration profile"};
  }
  return parse_calibration_file(text, path.string());
}

Status save_calibration_file(const std::filesystem::path& path, const CalibrationProfile& profile,
                             const std::optional<CalibrationStatus>& status_at_save) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error{ErrorCode::io,
                   "cannot write calibration file " + tmp.string() + ": " + std::strerror(errno)};
    }
    out << format_calibration_file(profile, status_at_save);
    out.flush();
    if (!out) {
      return Error{ErrorCode::io, "cannot write calibration file " + tmp.string()};
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    return Error{ErrorCode::io,
                 "cannot rename " + tmp.string() + " to " + path.string() + ": " + why};
  }
  return {};
}

}  // namespace swingspin::drivers::bno055
