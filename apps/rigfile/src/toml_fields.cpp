#include "toml_fields.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <system_error>
#include <utility>

namespace swingspin::rigfile::detail {
namespace {

std::string_view type_name(toml::node_type type) noexcept {
  switch (type) {
    case toml::node_type::none:
      return "nothing";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
  }
  return "an unknown type";
}

std::uint32_t line_or(const toml::node& node, std::uint32_t fallback) noexcept {
  const std::uint32_t line = node.source().begin.line;
  return line != 0 ? line : fallback;
}

// nullopt for a node that is neither a float nor an integer.
std::optional<double> as_number(const toml::node& node) noexcept {
  if (const auto* f = node.as_floating_point()) {
    return f->get();
  }
  if (const auto* i = node.as_integer()) {
    return static_cast<double>(i->get());
  }
  return std::nullopt;
}

// Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + string.
std::string enclosed(std::string_view open, std::string_view body, std::string_view close) {
  std::string out(open);
  out += body;
  out += close;
  return out;
}

}  // namespace

Error located_error(ErrorCode code, std::string_view source, std::uint32_t line,
                    std::string_view what) {
  std::string message(source);
  message += ':';
  message += std::to_string(line);
  message += ": ";
  message += what;
  return Error{code, std::move(message)};
}

std::string format_number(double value) {
  if (std::isnan(value)) {
    return "nan";
  }
  if (std::isinf(value)) {
    return value > 0.0 ? "inf" : "-inf";
  }
  std::array<char, 64> buffer{};
  const auto written = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                     std::chars_format::general, 10);
  return {buffer.data(), written.ptr};
}

namespace {

// The text of a key for a message: its first characters, trimmed.
std::string key_preview(std::string_view segment) {
  while (!segment.empty() && (segment.front() == ' ' || segment.front() == '\t')) {
    segment.remove_prefix(1);
  }
  while (!segment.empty() &&
         (segment.back() == ' ' || segment.back() == '\t' || segment.back() == '\r')) {
    segment.remove_suffix(1);
  }
  constexpr std::size_t kShown = 40;
  std::string out(segment.substr(0, kShown));
  if (segment.size() > kShown) {
    out += "...";
  }
  return out;
}

// The end of the string that starts at `i` (a quote), past its closing
// quote; `line` counts the line breaks inside. A single-line string ends at
// a line break (left unconsumed) when it has no closing quote.
std::size_t skip_string(std::string_view text, std::size_t i, std::uint32_t& line) {
  const char quote = text[i];
  const bool basic = quote == '"';
  const bool multi = text.substr(i, 3) == std::string_view(basic ? R"(""")" : "'''");
  std::size_t j = i + (multi ? 3 : 1);
  while (j < text.size()) {
    const char c = text[j];
    if (basic && c == '\\') {
      j += 2;  // the escaped character (a line break after it still counts below)
      if (j - 1 < text.size() && text[j - 1] == '\n') {
        ++line;
      }
      continue;
    }
    if (c == '\n') {
      if (!multi) {
        return j;
      }
      ++line;
    } else if (c == quote) {
      if (!multi) {
        return j + 1;
      }
      if (text.substr(j, 3) == text.substr(i, 3)) {
        // Up to two quotes may stand just before the closing three.
        std::size_t run = 3;
        while (run < 5 && j + run < text.size() && text[j + run] == quote) {
          ++run;
        }
        return j + run;
      }
    }
    ++j;
  }
  return text.size();
}

}  // namespace

Status check_toml_shape(std::string_view text, std::string_view source) {
  if (text.size() > kMaxTomlFileBytes) {
    return located_error(ErrorCode::out_of_range, source, 1,
                         "larger than " + std::to_string(kMaxTomlFileBytes) +
                             " bytes (1 MiB): not a file this program reads");
  }
  std::uint32_t line = 1;
  std::size_t nesting = 0;        // open arrays and inline tables
  bool in_header = false;         // between a header's [ and its line's end
  bool line_has_content = false;  // a character other than blanks on this line
  std::size_t segment_start = 0;  // text since the last , = [ ] { } or line break
  std::uint32_t segment_line = 1;
  std::size_t dots = 0;  // dots outside strings in that text
  Status result;         // the first error found, once found
  const auto end_segment = [&](std::size_t at) {
    if (result.ok() && dots + 1 > kMaxKeyParts) {
      result = located_error(ErrorCode::out_of_range, source, segment_line,
                             "a key of " + std::to_string(dots + 1) + " parts (`" +
                                 key_preview(text.substr(segment_start, at - segment_start)) +
                                 "`): table headers and dotted keys may have at most " +
                                 std::to_string(kMaxKeyParts) + " parts in this file");
    }
    dots = 0;
    segment_start = at + 1;
    segment_line = line;
  };
  std::size_t i = 0;
  while (i < text.size() && result.ok()) {
    const char c = text[i];
    switch (c) {
      case '\n':
        end_segment(i);
        ++line;
        segment_line = line;
        in_header = false;
        line_has_content = false;
        ++i;
        continue;
      case '#':
        while (i < text.size() && text[i] != '\n') {
          ++i;
        }
        continue;
      case '"':
      case '\'':
        line_has_content = true;
        i = skip_string(text, i, line);
        continue;
      case '[':
      case '{':
        end_segment(i);
        if (c == '[' && nesting == 0 && (!line_has_content || in_header)) {
          in_header = true;  // [table] or [[array.of.tables]]
        } else if (++nesting > kMaxValueNesting) {
          result = located_error(ErrorCode::out_of_range, source, line,
                                 "arrays and inline tables nested more than " +
                                     std::to_string(kMaxValueNesting) + " deep");
        }
        break;
      case ']':
      case '}':
        end_segment(i);
        if (!in_header && nesting > 0) {
          --nesting;
        }
        break;
      case ',':
      case '=':
        end_segment(i);
        break;
      case '.':
        ++dots;
        break;
      default:
        break;
    }
    if (c != ' ' && c != '\t' && c != '\r') {
      line_has_content = true;
    }
    ++i;
  }
  end_segment(text.size());
  return result;
}

Result<std::string> read_text_file(const std::string& path, std::size_t max_bytes,
                                   std::string_view what) {
  const std::string name(what);
  if (path.empty()) {
    return Error{ErrorCode::not_found, "no " + name + " given (the path is empty)"};
  }
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) {
    return Error{ErrorCode::not_found, name + " not found: " + path};
  }
  if (std::filesystem::is_directory(status)) {
    return Error{ErrorCode::not_found, name + " " + path + " is a directory, not a file"};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{ErrorCode::not_found, "cannot open " + name + " " + path};
  }
  // In chunks, so that a large cap costs memory only for what is there.
  std::string text;
  constexpr std::size_t kChunk = std::size_t{64} << 10U;
  while (in && text.size() <= max_bytes) {
    const std::size_t old = text.size();
    const std::size_t want = std::min(kChunk, max_bytes + 1 - old);
    text.resize(old + want);
    in.read(text.data() + old, static_cast<std::streamsize>(want));
    text.resize(old + static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) {
    return Error{ErrorCode::not_found, "cannot read " + name + " " + path};
  }
  if (text.size() > max_bytes) {
    return Error{ErrorCode::out_of_range, name + " " + path + " is larger than " +
                                              std::to_string(max_bytes) +
                                              " bytes: refused (not a file this program writes)"};
  }
  return text;
}

TableReader::TableReader(const toml::table& table, std::string path, std::string header,
                         std::string_view source)
    : table_(&table), path_(std::move(path)), header_(std::move(header)), source_(source) {}

std::string TableReader::header_path(std::string_view key) const {
  // The header without brackets: "[[joint]]" -> "joint", "[joint.servo]" -> "joint.servo".
  std::string_view parent(header_);
  while (!parent.empty() && parent.front() == '[') {
    parent.remove_prefix(1);
  }
  while (!parent.empty() && parent.back() == ']') {
    parent.remove_suffix(1);
  }
  std::string out(parent);
  if (!out.empty()) {
    out += '.';
  }
  out += key;
  return out;
}

bool TableReader::has(std::string_view key) const {
  return table_->contains(key);
}

std::string TableReader::key_path(std::string_view key) const {
  if (path_.empty()) {
    return std::string(key);
  }
  std::string out = path_;
  out += '.';
  out += key;
  return out;
}

std::uint32_t TableReader::line() const {
  return line_or(*table_, 1);
}

std::uint32_t TableReader::line_of(std::string_view key) const {
  const toml::node* node = table_->get(key);
  return node != nullptr ? line_or(*node, line()) : line();
}

Error TableReader::error(ErrorCode code, std::string_view key, std::string_view what) const {
  return located_error(code, source_, line_of(key), key_path(key) + ": " + std::string(what));
}

Error TableReader::table_error(ErrorCode code, std::string_view what) const {
  const std::string name = path_.empty() ? std::string("(document)") : path_;
  return located_error(code, source_, line(), name + ": " + std::string(what));
}

Status TableReader::check_keys(std::initializer_list<std::string_view> known) const {
  const toml::key* first_unknown = nullptr;
  std::uint32_t first_line = 0;
  for (const auto& [key, node] : *table_) {
    if (std::find(known.begin(), known.end(), key.str()) != known.end()) {
      continue;
    }
    const std::uint32_t key_line = line_or(node, line());
    if (first_unknown == nullptr || key_line < first_line) {
      first_unknown = &key;
      first_line = key_line;
    }
  }
  if (first_unknown == nullptr) {
    return {};
  }
  std::string what = key_path(first_unknown->str()) + ": unknown key; expected one of: ";
  bool first = true;
  for (const std::string_view k : known) {
    if (!first) {
      what += ", ";
    }
    what += k;
    first = false;
  }
  return located_error(ErrorCode::parse, source_, first_line, what);
}

Result<const toml::node*> TableReader::require(std::string_view key) const {
  const toml::node* node = table_->get(key);
  if (node == nullptr) {
    const std::string where = header_.empty() ? std::string("at the top level") : "in " + header_;
    return error(ErrorCode::parse, key, "missing (required " + where + ")");
  }
  return node;
}

Error TableReader::type_error(std::string_view key, const toml::node& node,
                              std::string_view expected) const {
  return error(
      ErrorCode::parse, key,
      "expected " + std::string(expected) + ", got " + std::string(type_name(node.type())));
}

Result<double> TableReader::number(std::string_view key) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const std::optional<double> value = as_number(**node);
  if (!value) {
    return type_error(key, **node, "a number");
  }
  if (!std::isfinite(*value)) {
    return error(ErrorCode::non_finite, key,
                 "must be a finite number, got " + format_number(*value));
  }
  return *value;
}

Result<double> TableReader::number_or(std::string_view key, double fallback) const {
  return has(key) ? number(key) : Result<double>(fallback);
}

Result<std::int64_t> TableReader::integer(std::string_view key) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* value = (*node)->as_integer();
  if (value == nullptr) {
    return type_error(key, **node, "an integer");
  }
  return value->get();
}

Result<std::int64_t> TableReader::integer_or(std::string_view key, std::int64_t fallback) const {
  return has(key) ? integer(key) : Result<std::int64_t>(fallback);
}

Result<std::string> TableReader::string(std::string_view key) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* value = (*node)->as_string();
  if (value == nullptr) {
    return type_error(key, **node, "a string");
  }
  return value->get();
}

Result<std::string> TableReader::string_or(std::string_view key, std::string fallback) const {
  return has(key) ? string(key) : Result<std::string>(std::move(fallback));
}

Result<bool> TableReader::boolean_or(std::string_view key, bool fallback) const {
  if (!has(key)) {
    return fallback;
  }
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* value = (*node)->as_boolean();
  if (value == nullptr) {
    return type_error(key, **node, "true or false");
  }
  return value->get();
}

Result<std::vector<double>> TableReader::numbers(std::string_view key, std::size_t count) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* array = (*node)->as_array();
  const std::string count_text = std::to_string(count);
  if (array == nullptr) {
    return type_error(key, **node, "an array of " + count_text + " numbers");
  }
  if (array->size() != count) {
    return error(ErrorCode::parse, key,
                 "expected " + count_text + " numbers, got " + std::to_string(array->size()));
  }
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const toml::node& element = *array->get(i);
    const std::uint32_t line = line_or(element, line_of(key));
    const std::string where =
        key_path(key) + ": element " + std::to_string(i + 1) + " of " + count_text;
    const std::optional<double> value = as_number(element);
    if (!value) {
      return located_error(
          ErrorCode::parse, source_, line,
          where + ": expected a number, got " + std::string(type_name(element.type())));
    }
    if (!std::isfinite(*value)) {
      return located_error(ErrorCode::non_finite, source_, line,
                           where + ": must be a finite number, got " + format_number(*value));
    }
    out.push_back(*value);
  }
  return out;
}

Result<Eigen::Vector3d> TableReader::vector3(std::string_view key) const {
  auto values = numbers(key, 3);
  if (!values) {
    return values.error();
  }
  return Eigen::Vector3d((*values)[0], (*values)[1], (*values)[2]);
}

Result<TableReader> TableReader::table(std::string_view key) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* sub = (*node)->as_table();
  if (sub == nullptr) {
    return type_error(key, **node, "a table [" + key_path(key) + "]");
  }
  return TableReader(*sub, key_path(key), enclosed("[", header_path(key), "]"), source_);
}

Result<std::vector<TableReader>> TableReader::tables(std::string_view key) const {
  auto node = require(key);
  if (!node) {
    return node.error();
  }
  const auto* array = (*node)->as_array();
  const std::string expected = "[[" + key_path(key) + "]] tables (an array of tables)";
  if (array == nullptr) {
    return type_error(key, **node, expected);
  }
  std::vector<TableReader> out;
  out.reserve(array->size());
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    const auto* sub = element.as_table();
    const std::string path = key_path(key) + "[" + std::to_string(i + 1) + "]";
    if (sub == nullptr) {
      return located_error(
          ErrorCode::parse, source_, line_or(element, line_of(key)),
          path + ": expected a table, got " + std::string(type_name(element.type())));
    }
    out.emplace_back(*sub, path, enclosed("[[", header_path(key), "]]"), source_);
  }
  return out;
}

}  // namespace swingspin::rigfile::detail
