// Typed, located reads from a toml++ table, for the rig-file parser. Every
// error says where: "source:line: key.path: what".
//
// A TableReader is a view: the table and the source name must outlive it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>
#include <Eigen/Core>

#include "swingspin/core/error.hpp"
#include "swingspin/core/result.hpp"

namespace swingspin::rigfile::detail {

/// "source:line: what".
Error located_error(ErrorCode code, std::string_view source, std::uint32_t line,
                    std::string_view what);

/// A double for messages, to 10 significant digits ("1500", "0.3", "nan").
std::string format_number(double value);

/// The TOML files the program reads (rig files, calibration files) are
/// hand-sized: a few kilobytes. Anything larger is refused unread.
inline constexpr std::size_t kMaxTomlFileBytes = std::size_t{1} << 20U;
/// The most parts a key may have, in a table header ([a.b.c]) or a dotted
/// key (a.b.c = 1); a rig file needs 3 ([devices.sensor], servo.bus).
inline constexpr std::size_t kMaxKeyParts = 8;
/// The deepest nesting of arrays and inline tables (a rig file needs 1).
inline constexpr std::size_t kMaxValueNesting = 16;

/// Checks TOML text before it reaches the parser, which recurses once per
/// level of nesting and overflows the stack on a key of some ten thousand
/// parts: out_of_range for text over kMaxTomlFileBytes, for a key of more
/// than kMaxKeyParts parts or arrays and inline tables nested deeper than
/// kMaxValueNesting ("source:line: ..."). It over-counts, never under: every
/// dot outside strings and comments between two of , = [ ] { } or a line
/// break counts as a key separator (a valid value has at most one).
Status check_toml_shape(std::string_view text, std::string_view source);

/// Reads the file at `path` whole when it is at most `max_bytes` long,
/// never reading more than max_bytes + 1 bytes. Errors: not_found (absent,
/// a directory, unreadable: "cannot read <what> <path>"), out_of_range
/// (larger than max_bytes). `what` names the file in messages ("rig file").
Result<std::string> read_text_file(const std::string& path, std::size_t max_bytes,
                                   std::string_view what);

class TableReader {
 public:
  /// `path` is the table's key path: "" for the document, "rig",
  /// "joint[2].servo"; `header` how the file names it ("[rig]",
  /// "[[joint]]", "[joint.servo]"; "" for the document).
  TableReader(const toml::table& table, std::string path, std::string header,
              std::string_view source);

  [[nodiscard]] bool has(std::string_view key) const;
  /// The key's dotted path, e.g. "joint[2].servo.min".
  [[nodiscard]] std::string key_path(std::string_view key) const;
  /// The line of the table (its [header], or 1 for the document).
  [[nodiscard]] std::uint32_t line() const;
  /// The line of the key's value; the table's line when the key is absent.
  [[nodiscard]] std::uint32_t line_of(std::string_view key) const;

  /// An error located at the key (or at the table when the key is absent).
  [[nodiscard]] Error error(ErrorCode code, std::string_view key, std::string_view what) const;
  /// An error located at the table as a whole.
  [[nodiscard]] Error table_error(ErrorCode code, std::string_view what) const;

  /// parse error at the first key (in file order) not among `known`.
  [[nodiscard]] Status check_keys(std::initializer_list<std::string_view> known) const;

  /// A required finite number (a TOML float or integer).
  [[nodiscard]] Result<double> number(std::string_view key) const;
  [[nodiscard]] Result<double> number_or(std::string_view key, double fallback) const;
  /// A required TOML integer (a float such as 1.0 is the wrong type).
  [[nodiscard]] Result<std::int64_t> integer(std::string_view key) const;
  [[nodiscard]] Result<std::int64_t> integer_or(std::string_view key, std::int64_t fallback) const;
  /// A required string.
  [[nodiscard]] Result<std::string> string(std::string_view key) const;
  [[nodiscard]] Result<std::string> string_or(std::string_view key, std::string fallback) const;
  /// An optional boolean (true/false; 1 or "yes" are the wrong type).
  [[nodiscard]] Result<bool> boolean_or(std::string_view key, bool fallback) const;
  /// A required array of exactly `count` finite numbers.
  [[nodiscard]] Result<std::vector<double>> numbers(std::string_view key, std::size_t count) const;
  [[nodiscard]] Result<Eigen::Vector3d> vector3(std::string_view key) const;
  /// A required sub-table.
  [[nodiscard]] Result<TableReader> table(std::string_view key) const;
  /// A required array of tables ([[key]]), the readers' paths "key[1]",
  /// "key[2]", ... The array may be empty.
  [[nodiscard]] Result<std::vector<TableReader>> tables(std::string_view key) const;

 private:
  [[nodiscard]] std::string header_path(std::string_view key) const;
  [[nodiscard]] Result<const toml::node*> require(std::string_view key) const;
  [[nodiscard]] Error type_error(std::string_view key, const toml::node& node,
                                 std::string_view expected) const;

  const toml::table* table_;
  std::string path_;
  std::string header_;
  std::string_view source_;
};

}  // namespace swingspin::rigfile::detail
