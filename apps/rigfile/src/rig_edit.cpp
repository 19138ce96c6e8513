#include "swingspin/rigfile/rig_edit.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <tuple>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "swingspin/rigfile/rigfile.hpp"
#include "toml_fields.hpp"

namespace swingspin::rigfile {
namespace {

// The byte offset of a toml++ source position (1-based line, and 1-based
// column counted in UTF-8 code points), or npos when it lies outside.
std::size_t byte_offset(std::string_view text, const toml::source_position& at) {
  std::size_t pos = 0;
  for (std::uint32_t line = 1; line < at.line; ++line) {
    pos = text.find('\n', pos);
    if (pos == std::string_view::npos) {
      return std::string_view::npos;
    }
    ++pos;
  }
  for (std::uint32_t column = 1; column < at.column; ++column) {
    if (pos >= text.size() || text[pos] == '\n') {
      return std::string_view::npos;
    }
    ++pos;
    while (pos < text.size() && (static_cast<unsigned char>(text[pos]) & 0xC0U) == 0x80U) {
      ++pos;  // a continuation byte of the same code point
    }
  }
  return pos;
}

// A servo zero as the file will hold it: whole numbers with one decimal,
// as the shipped rigs write them, else the shortest text that reads back
// to the same double.
std::string number_text(double v) {
  if (std::abs(v - std::round(v)) < 1e-9 && std::abs(v) < 1e9) {
    std::array<char, 32> buf{};
    std::snprintf(buf.data(), buf.size(), "%.1f", std::round(v));
    return buf.data();
  }
  std::array<char, 32> buf{};
  const auto written = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  std::string out(buf.data(), written.ptr);
  if (out.find_first_of(".e") == std::string::npos) {
    out += ".0";
  }
  return out;
}

struct Replacement {
  std::size_t begin = 0;
  std::size_t end = 0;
  std::string text;
};

}  // namespace

Result<std::string> edit_servo_calibration(std::string_view text, const std::string& source_name,
                                           std::size_t joint_index, const ServoCalibration& c,
                                           const JointLimitsEdit& limits) {
  if (!std::isfinite(c.zero_units)) {
    return Error{ErrorCode::non_finite, source_name + ": the new servo zero is not finite"};
  }
  if (c.direction != 1 && c.direction != -1) {
    return Error{ErrorCode::out_of_range, source_name + ": the new direction must be 1 or -1"};
  }
  if (auto shape = detail::check_toml_shape(text, source_name); !shape) {
    return shape.error();
  }
  // The values to replace, found by the parser (never by scanning lines: a
  // multi-line string may hold text that looks like a table).
  toml::table document;
  try {
    document = toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    return detail::located_error(ErrorCode::parse, source_name, e.source().begin.line,
                                 "TOML syntax error: " + std::string(e.description()));
  }
  const std::string servo_path = "joint[" + std::to_string(joint_index + 1) + "].servo";
  const toml::table* servo = nullptr;
  const toml::table* joint = nullptr;
  if (const toml::array* joints = document["joint"].as_array();
      joints != nullptr && joint_index < joints->size()) {
    joint = joints->get(joint_index)->as_table();
    if (joint != nullptr) {
      servo = (*joint)["servo"].as_table();
    }
  }
  if (servo == nullptr) {
    return Error{ErrorCode::parse,
                 source_name + ": " + servo_path + ": no such table (the file has no [[joint]] " +
                     std::to_string(joint_index + 1) + " with a [joint.servo] table)"};
  }
  std::vector<std::pair<std::string_view, std::string>> servo_keys{
      {"zero", number_text(c.zero_units)}, {"direction", std::to_string(c.direction)}};
  std::vector<std::pair<std::string_view, std::string>> joint_keys;
  for (const auto& [key, value] : {std::pair{std::string_view("min_deg"), limits.min_deg},
                                   std::pair{std::string_view("max_deg"), limits.max_deg}}) {
    if (!value) {
      continue;
    }
    if (!std::isfinite(*value)) {
      return Error{ErrorCode::non_finite,
                   source_name + ": the new " + std::string(key) + " is not finite"};
    }
    joint_keys.emplace_back(key, number_text(*value));
  }
  const std::string joint_path = "joint[" + std::to_string(joint_index + 1) + "]";
  std::vector<Replacement> edits;
  std::vector<std::tuple<const toml::table*, const std::string*, std::string_view, std::string>>
      keys;
  for (const auto& [key, value] : servo_keys) {
    keys.emplace_back(servo, &servo_path, key, value);
  }
  for (const auto& [key, value] : joint_keys) {
    keys.emplace_back(joint, &joint_path, key, value);
  }
  for (const auto& [table, path, key, value] : keys) {
    const toml::node* node = table->get(key);
    std::string where = source_name;
    where += ": ";
    where += *path;
    if (node == nullptr) {
      where += ": no ";
      where += key;
      return Error{ErrorCode::parse, where + " key to replace (the file must spell it out)"};
    }
    const std::size_t begin = byte_offset(text, node->source().begin);
    const std::size_t end = byte_offset(text, node->source().end);
    if (begin == std::string_view::npos || end == std::string_view::npos || end <= begin) {
      where += '.';
      where += key;
      return Error{ErrorCode::parse, where + ": cannot locate its value in the text"};
    }
    edits.push_back(Replacement{begin, end, value});
  }
  // From the back, so that the offsets in front stay valid.
  std::sort(edits.begin(), edits.end(),
            [](const Replacement& a, const Replacement& b) { return a.begin > b.begin; });
  std::string out(text);
  for (const Replacement& r : edits) {
    out.replace(r.begin, r.end - r.begin, r.text);
  }
  // The edited file must still describe a valid rig.
  auto rig = parse_rig(out, source_name);
  if (!rig) {
    return Error{rig.error().code,
                 "the new calibration would make the rig file invalid: " + rig.error().message};
  }
  return out;
}

Status write_servo_calibration(const std::string& path, std::size_t joint_index,
                               const ServoCalibration& c, const JointLimitsEdit& limits) {
  auto text = detail::read_text_file(path, detail::kMaxTomlFileBytes, "rig file");
  if (!text) {
    return text.error();
  }
  auto edited = edit_servo_calibration(*text, path, joint_index, c, limits);
  if (!edited) {
    return edited.error();
  }
  const std::string tmp = path + ".swingspin-new";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << *edited;
    out.flush();
    if (!out) {
      std::filesystem::remove(tmp);
      return Error{ErrorCode::io, "cannot write " + tmp + " (the rig file is unchanged)"};
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    return Error{ErrorCode::io,
                 "cannot replace " + path + ": " + ec.message() + " (the rig file is unchanged)"};
  }
  return {};
}

}  // namespace swingspin::rigfile
