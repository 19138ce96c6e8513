#include "swingspin/sequence/sequence.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <system_error>
#include <utility>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/isb.hpp"
#include "swingspin/core/quaternion.hpp"

namespace swingspin::sequence {
namespace {

constexpr std::string_view kSpaces = " \t\r\v\f";
constexpr double kMaxRelativeAngle_deg = 180.0;
/// The longest `wait` a sequence may hold (the session holds no longer).
constexpr double kMaxWait_s = 3600.0;

// The keywords a line may start with, and what each takes (for messages).
struct Keyword {
  std::string_view name;
  std::string_view usage;
};
constexpr std::array kKeywords{
    Keyword{"name", "name <text>"},
    Keyword{"description", "description <text>"},
    Keyword{"mode", "mode swing_then_spin|direct|joint"},
    Keyword{"label", "label <text>"},
    Keyword{"home", "home"},
    Keyword{"isb", "isb <plane_deg> <elevation_deg> <axial_deg>"},
    Keyword{"quaternion", "quaternion <w> <x> <y> <z>"},
    Keyword{"rotate", "rotate <ax> <ay> <az> <angle_deg>"},
    Keyword{"swing", "swing <ax> <ay> <az> <angle_deg>"},
    Keyword{"point", "point <dx> <dy> <dz>"},
    Keyword{"spin", "spin <angle_deg>"},
    Keyword{"wait", "wait <seconds>"},
};

std::string_view usage_of(std::string_view keyword) {
  for (const Keyword& k : kKeywords) {
    if (k.name == keyword) {
      return k.usage;
    }
  }
  return {};
}

std::string in_quotes(std::string_view word) {
  std::string out;
  out.reserve(word.size() + 2);
  out += '"';
  out += word;
  out += '"';
  return out;
}

std::string_view trim(std::string_view s) {
  const std::size_t first = s.find_first_not_of(kSpaces);
  if (first == std::string_view::npos) {
    return {};
  }
  const std::size_t last = s.find_last_not_of(kSpaces);
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split_words(std::string_view s) {
  std::vector<std::string_view> words;
  std::size_t pos = 0;
  while (true) {
    const std::size_t begin = s.find_first_not_of(kSpaces, pos);
    if (begin == std::string_view::npos) {
      break;
    }
    const std::size_t end = std::min(s.find_first_of(kSpaces, begin), s.size());
    words.push_back(s.substr(begin, end - begin));
    pos = end;
  }
  return words;
}

std::string join(const std::vector<std::string_view>& words) {
  std::string out;
  for (const std::string_view w : words) {
    if (!out.empty()) {
      out += ' ';
    }
    out += w;
  }
  return out;
}

// Shortest round-trip text of a number, with tiny rounding residue shown as 0.
std::string format_number(double v) {
  if (std::abs(v) < 1e-12) {
    v = 0.0;
  }
  std::array<char, 32> buf{};
  const auto [end, ec] =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 6);
  if (ec != std::errc{}) {
    return "?";
  }
  return {buf.data(), end};
}

std::string format_vector(const Eigen::Vector3d& v) {
  return format_number(v.x()) + " " + format_number(v.y()) + " " + format_number(v.z());
}

std::string default_name(const std::string& source_name) {
  std::string stem = std::filesystem::path(source_name).stem().string();
  return stem.empty() ? source_name : stem;
}

std::string lower_case(std::string_view word) {
  std::string out(word);
  std::transform(out.begin(), out.end(), out.begin(), [](char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  });
  return out;
}

// Edit distance with adjacent transpositions (optimal string alignment),
// for "did you mean" on a mistyped keyword: "wiat" is one edit from "wait".
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t width = b.size() + 1;
  std::vector<std::size_t> d((a.size() + 1) * width);
  const auto at = [&](std::size_t i, std::size_t j) -> std::size_t& { return d[i * width + j]; };
  for (std::size_t i = 0; i <= a.size(); ++i) {
    at(i, 0) = i;
  }
  for (std::size_t j = 0; j <= b.size(); ++j) {
    at(0, j) = j;
  }
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      at(i, j) = std::min({at(i - 1, j) + 1, at(i, j - 1) + 1, at(i - 1, j - 1) + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        at(i, j) = std::min(at(i, j), at(i - 2, j - 2) + 1);
      }
    }
  }
  return at(a.size(), b.size());
}

// The keyword a mistyped word most likely meant (case ignored, at most two
// edits and fewer than half the word), or empty.
std::string_view nearest_keyword(std::string_view word) {
  const std::string lower = lower_case(word);
  std::string_view best;
  std::size_t best_distance = 3;
  for (const Keyword& k : kKeywords) {
    const std::size_t d = edit_distance(lower, k.name);
    if (d < best_distance && 2 * d < k.name.size()) {
      best = k.name;
      best_distance = d;
    }
  }
  return best;
}

// A number followed by a unit ("90deg", "2s"): the format wants the number
// alone.
bool is_unit_suffix(std::string_view suffix) {
  constexpr std::array<std::string_view, 11> kUnits{"deg",      "degs",   "degree", "degrees",
                                                    "\xC2\xB0", "rad",    "s",      "sec",
                                                    "secs",     "second", "seconds"};
  const std::string lower = lower_case(suffix);
  return std::ranges::any_of(kUnits, [&](std::string_view unit) { return lower == unit; });
}

// The humerus long axis (Y, from the elbow up to the shoulder) in thorax
// coordinates; the arm (shoulder to elbow) is its negative.
Eigen::Vector3d long_axis(const Rotation& q_thorax_humerus) {
  return q_thorax_humerus * Eigen::Vector3d::UnitY();
}

class Parser {
 public:
  Parser(const std::string& source_name, const Rotation& start)
      : source_(source_name), previous_(start) {}

  Status parse_line(std::size_t number, std::string_view content);
  Result<Sequence> finish();

 private:
  [[nodiscard]] Error error(ErrorCode code, const std::string& message) const {
    return Error{code, source_ + ":" + std::to_string(line_) + ": " + message};
  }

  Status header(std::string_view keyword, std::string_view rest);
  Status label(std::string_view rest);
  Status mode(const std::vector<std::string_view>& words);
  Status step(const std::vector<std::string_view>& words);

  Status expect_count(const std::vector<std::string_view>& words, std::size_t count) const;
  [[nodiscard]] Result<double> number(std::string_view word, std::string_view keyword) const;
  /// words[1..] as numbers, after checking there are exactly N of them.
  template <std::size_t N>
  Result<std::array<double, N>> numbers(const std::vector<std::string_view>& words) const;
  [[nodiscard]] Result<double> relative_angle_rad(std::string_view word, double angle_deg) const;
  /// v normalised, or zero_length quoting words[1..3].
  [[nodiscard]] Result<Eigen::Vector3d> direction(const std::vector<std::string_view>& words,
                                                  const Eigen::Vector3d& v,
                                                  std::string_view what) const;

  Result<Rotation> target(const std::vector<std::string_view>& words);
  Result<Rotation> isb_target(const std::vector<std::string_view>& words) const;
  Result<Rotation> quaternion_target(const std::vector<std::string_view>& words) const;
  Result<Rotation> rotate_target(const std::vector<std::string_view>& words, bool swing_only) const;
  Result<Rotation> point_target(const std::vector<std::string_view>& words) const;
  Result<Rotation> spin_target(const std::vector<std::string_view>& words) const;

  void push(StepKind kind, const Rotation& target, double wait_s);

  std::string source_;
  Rotation previous_;
  PlanMode mode_ = PlanMode::swing_then_spin;
  std::optional<std::string> label_;
  std::size_t label_line_ = 0;
  std::size_t name_line_ = 0;
  bool has_move_ = false;
  Sequence sequence_;
  std::size_t line_ = 0;
  std::string_view text_;
};

Status Parser::parse_line(std::size_t number, std::string_view content) {
  line_ = number;
  text_ = content;
  const std::vector<std::string_view> words = split_words(content);
  const std::string_view keyword = words.front();
  const std::string_view rest = trim(content.substr(keyword.size()));
  if (keyword == "name" || keyword == "description") {
    return header(keyword, rest);
  }
  if (keyword == "label") {
    return label(rest);
  }
  if (keyword == "mode") {
    return mode(words);
  }
  return step(words);
}

Status Parser::header(std::string_view keyword, std::string_view rest) {
  if (rest.empty()) {
    return error(ErrorCode::parse, in_quotes(keyword) + " needs a text after it (" +
                                       std::string(usage_of(keyword)) + ")");
  }
  if (keyword == "name") {
    if (name_line_ != 0) {
      return error(ErrorCode::parse, "a second " + in_quotes("name") + " (the first is on line " +
                                         std::to_string(name_line_) + ")");
    }
    name_line_ = line_;
    sequence_.name = std::string(rest);
    return {};
  }
  if (!sequence_.description.empty()) {
    sequence_.description += '\n';
  }
  sequence_.description += rest;
  return {};
}

Status Parser::label(std::string_view rest) {
  if (rest.empty()) {
    return error(ErrorCode::parse, in_quotes("label") + " needs a text after it (label <text>)");
  }
  if (label_) {
    return error(ErrorCode::parse, "a second " + in_quotes("label") +
                                       " before one step: the label " + in_quotes(*label_) +
                                       " on line " + std::to_string(label_line_) + " has no step");
  }
  label_ = std::string(rest);
  label_line_ = line_;
  return {};
}

Status Parser::mode(const std::vector<std::string_view>& words) {
  if (auto s = expect_count(words, 1); !s) {
    return s;
  }
  auto m = parse_plan_mode(words[1]);
  if (!m) {
    return error(ErrorCode::parse, m.error().message);
  }
  mode_ = *m;
  return {};
}

Status Parser::step(const std::vector<std::string_view>& words) {
  const std::string_view keyword = words.front();
  if (keyword == "wait") {
    auto t = numbers<1>(words);
    if (!t) {
      return t.error();
    }
    const double wait_s = (*t)[0];
    if (wait_s > kMaxWait_s) {
      return error(ErrorCode::out_of_range,
                   "wait " + in_quotes(words[1]) + " is longer than the longest wait, " +
                       format_number(kMaxWait_s) + " s (an hour): split the lesson instead");
    }
    if (wait_s < 0.0) {
      return error(ErrorCode::out_of_range, "wait " + in_quotes(words[1]) +
                                                " is negative: a wait is a time in seconds, 0 "
                                                "or more");
    }
    push(StepKind::wait, previous_, wait_s + 0.0);  // + 0.0: -0 becomes 0
    return {};
  }
  auto t = target(words);
  if (!t) {
    return t.error();
  }
  previous_ = *t;
  has_move_ = true;
  push(StepKind::move, *t, 0.0);
  return {};
}

void Parser::push(StepKind kind, const Rotation& target, double wait_s) {
  Step s;
  s.kind = kind;
  s.target = target.canonical();  // w >= 0, the form swingspin shows and serialises
  s.mode = mode_;
  s.wait_s = wait_s;
  s.label = label_.value_or(std::string());
  s.line = line_;
  s.text = std::string(text_);
  sequence_.steps.push_back(std::move(s));
  label_.reset();
}

Result<Sequence> Parser::finish() {
  if (label_) {
    line_ = label_line_;
    return error(ErrorCode::parse,
                 "the label " + in_quotes(*label_) + " is not followed by a move or a wait");
  }
  if (!has_move_) {
    return Error{ErrorCode::parse,
                 source_ +
                     ": the sequence has no moves (a sequence needs at least one target: "
                     "home, isb, quaternion, rotate, swing, point or spin)"};
  }
  if (name_line_ == 0) {
    sequence_.name = default_name(source_);
  }
  return std::move(sequence_);
}

Status Parser::expect_count(const std::vector<std::string_view>& words, std::size_t count) const {
  const std::size_t given = words.size() - 1;
  if (given == count) {
    return {};
  }
  const std::string keyword = in_quotes(words.front());
  const std::string usage = " (" + std::string(usage_of(words.front())) + ")";
  if (count == 0) {
    return error(ErrorCode::parse, keyword + " takes nothing after it, but " + in_quotes(words[1]) +
                                       " follows" + usage);
  }
  const std::string wanted = std::to_string(count) + (count == 1 ? " value" : " values");
  if (given < count) {
    return error(ErrorCode::parse,
                 keyword + " needs " + wanted + ", got " + std::to_string(given) + usage);
  }
  return error(ErrorCode::parse, keyword + " needs " + wanted + ", got " + std::to_string(given) +
                                     ": " + in_quotes(words[count + 1]) + " is one too many" +
                                     usage);
}

Result<double> Parser::number(std::string_view word, std::string_view keyword) const {
  // std::from_chars takes no leading '+'; a person may well write one.
  std::string_view digits = word;
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-' && digits[1] != '+') {
    digits.remove_prefix(1);
  }
  double v = 0.0;
  const char* const first = digits.data();
  const char* const last = digits.data() + digits.size();
  const auto [end, ec] = std::from_chars(first, last, v, std::chars_format::general);
  const std::string usage = " (" + std::string(usage_of(keyword)) + ")";
  if (ec == std::errc::result_out_of_range) {
    return error(ErrorCode::out_of_range,
                 in_quotes(word) + " is beyond the range of numbers this program can hold" + usage);
  }
  if (ec != std::errc{} || end != last) {
    std::string hint;
    if (word.find(',') != std::string_view::npos) {
      hint = ": separate numbers with spaces and write decimals with a point";
    } else if (ec == std::errc{} && is_unit_suffix(std::string_view(end, last))) {
      hint = ": write the number alone (angles are in degrees, waits in seconds)";
    }
    return error(ErrorCode::parse, in_quotes(word) + " is not a number" + hint + usage);
  }
  if (!std::isfinite(v)) {
    return error(ErrorCode::non_finite, in_quotes(word) + " is not a finite number" + usage);
  }
  return v;
}

template <std::size_t N>
Result<std::array<double, N>> Parser::numbers(const std::vector<std::string_view>& words) const {
  if (auto s = expect_count(words, N); !s) {
    return s.error();
  }
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    auto v = number(words[i + 1], words.front());
    if (!v) {
      return v.error();
    }
    out[i] = *v;
  }
  return out;
}

Result<double> Parser::relative_angle_rad(std::string_view word, double angle_deg) const {
  if (std::abs(angle_deg) > kMaxRelativeAngle_deg) {
    const double same_deg = rad_to_deg(wrap_angle_rad(deg_to_rad(angle_deg)));
    return error(ErrorCode::out_of_range,
                 "angle " + in_quotes(word) +
                     " is beyond 180 deg: the rig goes to each target the shorter way round, so "
                     "this would turn " +
                     format_number(same_deg) + " deg; split it into steps of at most 180 deg each");
  }
  return deg_to_rad(angle_deg);
}

Result<Eigen::Vector3d> Parser::direction(const std::vector<std::string_view>& words,
                                          const Eigen::Vector3d& v, std::string_view what) const {
  const double n = v.stableNorm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    const std::vector<std::string_view> given(words.begin() + 1, words.begin() + 4);
    return error(ErrorCode::zero_length,
                 std::string(what) + " " + in_quotes(join(given)) +
                     " is the zero vector: give a direction in thorax coordinates (X forward, "
                     "Y up, Z right), e.g. 0 0 1");
  }
  return Eigen::Vector3d(v / n);
}

Result<Rotation> Parser::target(const std::vector<std::string_view>& words) {
  const std::string_view keyword = words.front();
  if (keyword == "home") {
    if (auto s = expect_count(words, 0); !s) {
      return s.error();
    }
    return Rotation::identity();
  }
  if (keyword == "isb") {
    return isb_target(words);
  }
  if (keyword == "quaternion") {
    return quaternion_target(words);
  }
  if (keyword == "rotate" || keyword == "swing") {
    return rotate_target(words, keyword == "swing");
  }
  if (keyword == "point") {
    return point_target(words);
  }
  if (keyword == "spin") {
    return spin_target(words);
  }
  std::string message = "unknown keyword " + in_quotes(keyword);
  if (const std::string_view near = nearest_keyword(keyword); !near.empty()) {
    message += " (did you mean " + in_quotes(near) + "?";
    message += lower_case(keyword) == near ? " keywords are lower case)" : ")";
  } else {
    message += " (expected one of:";
    for (const Keyword& k : kKeywords) {
      message += " ";
      message += k.name;
    }
    message += ")";
  }
  return error(ErrorCode::parse, message);
}

Result<Rotation> Parser::isb_target(const std::vector<std::string_view>& words) const {
  auto a = numbers<3>(words);
  if (!a) {
    return a.error();
  }
  const auto [plane_deg, elevation_deg, axial_deg] = *a;
  if (elevation_deg < 0.0 || elevation_deg > 180.0) {
    return error(ErrorCode::out_of_range,
                 "elevation " + in_quotes(words[2]) +
                     " is outside 0..180 deg (0 = arm hanging, 180 = straight up); to move the "
                     "arm backwards use plane of elevation -90 with a positive elevation");
  }
  if (auto s = check_isb_deg(plane_deg, elevation_deg, axial_deg); !s) {
    return error(s.error().code, s.error().message);
  }
  return rotation_from_isb(deg_to_rad(plane_deg), deg_to_rad(elevation_deg), deg_to_rad(axial_deg));
}

Result<Rotation> Parser::quaternion_target(const std::vector<std::string_view>& words) const {
  auto q = numbers<4>(words);
  if (!q) {
    return q.error();
  }
  auto r = Rotation::from_quaternion(Quaternion::from_wxyz((*q)[0], (*q)[1], (*q)[2], (*q)[3]));
  if (!r) {
    const std::vector<std::string_view> given(words.begin() + 1, words.end());
    if (r.error().code == ErrorCode::zero_length) {
      return error(ErrorCode::zero_length,
                   "quaternion " + in_quotes(join(given)) + " is zero: it is no rotation");
    }
    return error(r.error().code, "quaternion " + in_quotes(join(given)) + ": " + r.error().message);
  }
  return *r;
}

Result<Rotation> Parser::rotate_target(const std::vector<std::string_view>& words,
                                       bool swing_only) const {
  auto v = numbers<4>(words);
  if (!v) {
    return v.error();
  }
  auto axis = direction(words, Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]),
                        swing_only ? "swing axis" : "rotate axis");
  if (!axis) {
    return axis.error();
  }
  auto angle_rad = relative_angle_rad(words[4], (*v)[3]);
  if (!angle_rad) {
    return angle_rad.error();
  }
  if (swing_only) {
    // A swing's axis lies in the plane perpendicular to the long axis
    // (essay: a swing moves the axis along a great circle and adds no
    // spin); any component along the long axis would be a spin.
    const Eigen::Vector3d y = long_axis(previous_);
    const double off_rad = std::asin(std::min(1.0, std::abs(axis->dot(y))));
    if (off_rad > kSwingPerpendicularTolerance_rad) {
      const std::vector<std::string_view> given(words.begin() + 1, words.begin() + 4);
      return error(ErrorCode::out_of_range,
                   "swing axis " + in_quotes(join(given)) + " is " +
                       format_number(rad_to_deg(off_rad)) +
                       " deg from perpendicular to the long axis (the humerus Y axis, now " +
                       format_vector(y) +
                       " in thorax coordinates): turning about it would also spin the arm; use "
                       "\"rotate\" to turn about any axis, or \"point\" to swing the arm to a "
                       "direction");
    }
  }
  return Rotation::from_unit_axis_angle(*axis, *angle_rad) * previous_;
}

Result<Rotation> Parser::point_target(const std::vector<std::string_view>& words) const {
  auto v = numbers<3>(words);
  if (!v) {
    return v.error();
  }
  auto d = direction(words, Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]), "point direction");
  if (!d) {
    return d.error();
  }
  const Eigen::Vector3d arm = -long_axis(previous_);
  const double angle_rad = std::atan2(arm.cross(*d).norm(), arm.dot(*d));
  if (angle_rad > std::numbers::pi - kPointAntiparallelTolerance_rad) {
    const std::vector<std::string_view> given(words.begin() + 1, words.end());
    return error(ErrorCode::out_of_range,
                 "point " + in_quotes(join(given)) +
                     " is straight back along the arm: a 180 deg swing has no single great "
                     "circle; use \"swing <ax> <ay> <az> 180\" to say which way, or point "
                     "in two steps");
  }
  auto swing = Rotation::between(arm, *d);
  if (!swing) {
    return error(swing.error().code, "point: " + swing.error().message);
  }
  return *swing * previous_;
}

Result<Rotation> Parser::spin_target(const std::vector<std::string_view>& words) const {
  auto v = numbers<1>(words);
  if (!v) {
    return v.error();
  }
  auto angle_rad = relative_angle_rad(words[1], (*v)[0]);
  if (!angle_rad) {
    return angle_rad.error();
  }
  return Rotation::from_unit_axis_angle(long_axis(previous_).normalized(), *angle_rad) * previous_;
}

}  // namespace

std::string_view to_string(StepKind kind) noexcept {
  switch (kind) {
    case StepKind::move:
      return "move";
    case StepKind::wait:
      return "wait";
  }
  return "unknown";
}

Result<Sequence> parse_sequence(std::string_view text, const std::string& source_name,
                                const Rotation& start) {
  constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";
  if (text.substr(0, kByteOrderMark.size()) == kByteOrderMark) {
    text.remove_prefix(kByteOrderMark.size());
  }
  Parser parser(source_name, start);
  std::size_t number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++number;
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) {
      continue;
    }
    if (auto s = parser.parse_line(number, line); !s) {
      return s.error();
    }
  }
  return parser.finish();
}

Result<Sequence> load_sequence_file(const std::string& path, const Rotation& start) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Error{ErrorCode::not_found, path + ": is a directory, not a sequence file"};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Error{ErrorCode::not_found, path + ": cannot be opened for reading"};
  }
  std::string text(kMaxSequenceFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) {
    return Error{ErrorCode::not_found, path + ": could not be read"};
  }
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxSequenceFileBytes) {
    return Error{ErrorCode::out_of_range, path + ": larger than " +
                                              std::to_string(kMaxSequenceFileBytes) +
                                              " bytes: not a sequence file"};
  }
  if (text.find('\0') != std::string::npos) {
    return Error{ErrorCode::parse, path + ": contains NUL bytes: not a text file"};
  }
  return parse_sequence(text, path, start);
}

}  // namespace swingspin::sequence
