// The bounds every file reader keeps before a parser sees the text: a size
// cap (1 MiB for the TOML files, 64 KiB for a BNO055 profile), read no
// further than the cap (so /dev/zero is refused, not read for ever), and a
// key depth cap (8 parts in a table header or dotted key, 16 levels of
// arrays and inline tables), which toml++ itself does not have: it recursed
// once per part and overflowed the stack on a key of ~32,000 parts (a 64 KB
// file; exit 139 in `drive --rig` and `readout --calibration`).
//
// The depth check is a scanner of its own; a generator of valid TOML that
// knows the depth of every key it writes (with decoys: dots, brackets and
// quotes inside strings and comments, floats, dates) checks that it refuses
// exactly the documents with a key over the cap, and toml++ checks that
// the generated documents are valid TOML.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <unistd.h>

#include <toml++/toml.h>

#include "swingspin/drivers/bno055.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/rigfile/devices.hpp"
#include "swingspin/rigfile/rig_edit.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "temp_dir.hpp"

#ifndef SWINGSPIN_TEST_RIGS_DIR
#error "SWINGSPIN_TEST_RIGS_DIR must name the source tree's rigs/ folder"
#endif

namespace swingspin {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kGimbalPath = std::string(SWINGSPIN_TEST_RIGS_DIR) + "/gimbal_yxy.toml";

/// A folder of its own for each test, removed after it.
class TempDir : public file_formats_test::TempDir {
 public:
  TempDir() : file_formats_test::TempDir("swingspin_limits_") {}
};

std::string dotted(const std::string& part, std::size_t parts) {
  std::string out = part;
  for (std::size_t i = 1; i < parts; ++i) {
    out += '.';
    out += part;
  }
  return out;
}

/// The shipped gimbal with `extra` appended on a line of its own.
std::string gimbal_with(const std::string& extra) {
  return read_text(kGimbalPath) + "\n" + extra + "\n";
}

int lines_of(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

void expect_depth_refusal(const Error& e, const std::string& where) {
  EXPECT_EQ(e.code, ErrorCode::out_of_range) << e.message;
  EXPECT_THAT(e.message, HasSubstr(where));
  EXPECT_THAT(e.message, HasSubstr("at most 8 parts"));
}

TEST(TomlDepth, AHeaderOf32000PartsIsRefusedWithItsLineBeforeTheParser) {
  const std::string base = read_text(kGimbalPath);
  const std::string text = base + "\n[" + dotted("a", 32000) + "]\n";
  auto rig = rigfile::parse_rig(text, "deep.toml");
  ASSERT_FALSE(rig);
  expect_depth_refusal(rig.error(), "deep.toml:" + std::to_string(lines_of(base) + 2) + ":");
  EXPECT_THAT(rig.error().message, HasSubstr("32000 parts"));
  EXPECT_THAT(rig.error().message, HasSubstr("`a.a.a.a"));
}

TEST(TomlDepth, DeepDottedKeysAreRefusedWhereverTheyStand) {
  const std::string key = dotted("k", 32000);
  for (const std::string& extra :
       {key + " = 1", "[[" + key + "]]", "x = { " + key + " = 1 }", "x = [ { " + key + " = 2 } ]",
        "\"q\" . " + dotted("'k'", 20) + " = 1"}) {
    auto rig = rigfile::parse_rig(gimbal_with(extra), "deep.toml");
    ASSERT_FALSE(rig) << extra.substr(0, 40);
    expect_depth_refusal(rig.error(), "deep.toml:");
  }
}

TEST(TomlDepth, EveryTomlReaderRefusesADeepKey) {
  const std::string deep = gimbal_with(dotted("a", 32000) + " = 1");
  auto devices = rigfile::parse_rig_devices(deep, "deep.toml");
  ASSERT_FALSE(devices);
  expect_depth_refusal(devices.error(), "deep.toml:");
  auto calibration = readout_io::parse_calibration(
      "[calibration]\nformat = 1\n[" + dotted("a", 32000) + "]\n", "cal.toml");
  ASSERT_FALSE(calibration);
  expect_depth_refusal(calibration.error(), "cal.toml:3:");
  auto edited =
      rigfile::edit_servo_calibration(deep, "deep.toml", 0, rigfile::ServoCalibration{1100.0, 1});
  ASSERT_FALSE(edited);
  expect_depth_refusal(edited.error(), "deep.toml:");
}

TEST(TomlDepth, ThroughTheFileLoadersToo) {
  const TempDir dir;
  const std::string rig_path = dir.write("deep.toml", gimbal_with(dotted("a", 32000) + " = 1"));
  auto rig = rigfile::load_rig_file(rig_path);
  ASSERT_FALSE(rig);
  expect_depth_refusal(rig.error(), rig_path + ":");
  auto devices = rigfile::load_rig_devices(rig_path);
  ASSERT_FALSE(devices);
  expect_depth_refusal(devices.error(), rig_path + ":");
  const std::string before = read_text(rig_path);
  auto written = rigfile::write_servo_calibration(rig_path, 0, rigfile::ServoCalibration{1100, 1});
  ASSERT_FALSE(written);
  EXPECT_EQ(read_text(rig_path), before) << "a refused edit leaves the file alone";
  const std::string cal_path = dir.write("cal.toml", "[" + dotted("a", 32000) + "]\n");
  auto calibration = readout_io::load_calibration(cal_path);
  ASSERT_FALSE(calibration);
  expect_depth_refusal(calibration.error(), cal_path + ":1:");
}

TEST(TomlDepth, KeysUpToEightPartsGoOnToTheParser) {
  // An unknown key of 8 parts: the rig file's own error, not the depth's.
  auto rig = rigfile::parse_rig(gimbal_with("[" + dotted("a", 8) + "]"), "ok.toml");
  ASSERT_FALSE(rig);
  EXPECT_EQ(rig.error().code, ErrorCode::parse) << rig.error().message;
  EXPECT_THAT(rig.error().message, HasSubstr("unknown key"));
  auto nine = rigfile::parse_rig(gimbal_with("[" + dotted("a", 9) + "]"), "ok.toml");
  ASSERT_FALSE(nine);
  EXPECT_THAT(nine.error().message, HasSubstr("a key of 9 parts"));
}

TEST(TomlDepth, DotsInStringsCommentsAndQuotedKeysAreNotKeyParts) {
  const std::string dots = dotted("1", 40);
  std::string text = read_text(kGimbalPath);
  const std::size_t at = text.find("description = ");
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = text.find('\n', at);
  text.replace(at, eol - at,
               "description = \"\"\"v" + dots + " [[a." + dots + "]] \"q\" \\\"" + dots +
                   "\"\"\"\"\"  # " + dots + "\n# [" + dots + "]");
  text += "\n# " + dots + " = 1\n";
  auto rig = rigfile::parse_rig(text, "decoys.toml");
  ASSERT_TRUE(rig) << rig.error().message;
  // A key whose single part holds the dots: an unknown key, not a deep one.
  auto quoted = rigfile::parse_rig(gimbal_with("\"" + dots + "\" = 1"), "quoted.toml");
  ASSERT_FALSE(quoted);
  EXPECT_EQ(quoted.error().code, ErrorCode::parse) << quoted.error().message;
  auto literal = rigfile::parse_rig(gimbal_with("'" + dots + "'.x = 1"), "literal.toml");
  ASSERT_FALSE(literal);
  EXPECT_THAT(literal.error().message, Not(HasSubstr("parts")));
}

TEST(TomlDepth, ArraysAndInlineTablesNestAtMostSixteenDeep) {
  const auto nested = [](int depth) {
    std::string v;
    for (int i = 0; i < depth; ++i) {
      v += i % 2 == 0 ? "[" : "{a=";
    }
    v += "1";
    for (int i = depth - 1; i >= 0; --i) {
      v += i % 2 == 0 ? "]" : "}";
    }
    return "x = " + v;
  };
  auto deep = rigfile::parse_rig(gimbal_with(nested(17)), "n.toml");
  ASSERT_FALSE(deep);
  EXPECT_EQ(deep.error().code, ErrorCode::out_of_range);
  EXPECT_THAT(deep.error().message, HasSubstr("nested more than 16 deep"));
  auto ok = rigfile::parse_rig(gimbal_with(nested(16)), "n.toml");
  ASSERT_FALSE(ok);
  EXPECT_THAT(ok.error().message, HasSubstr("unknown key")) << "16 levels reach the parser";
  // A multi-line array of arrays is one level per bracket, whatever its lines.
  auto lines = rigfile::parse_rig(gimbal_with("x = [\n  [1, 2],\n  [3, 4],\n]"), "n.toml");
  ASSERT_FALSE(lines);
  EXPECT_THAT(lines.error().message, HasSubstr("unknown key"));
}

// --- a generator of valid TOML with known key depths ---------------------

class TomlGenerator {
 public:
  explicit TomlGenerator(std::uint64_t seed) : rng_(seed) {}

  /// A document and the most parts any of its keys has.
  std::pair<std::string, std::size_t> document() {
    std::string out;
    deepest_ = 0;
    serial_ = 0;
    const int tables = pick(0, 4);
    out += pairs(pick(0, 3), 1);
    for (int t = 0; t < tables; ++t) {
      const std::size_t parts = depth();
      const bool array = coin();
      // Every header unique (a serial number in its last part).
      out += std::string(array ? "[[" : "[") + spaced_key(parts, true) + (array ? "]]" : "]") +
             decoy_comment() + "\n";
      out += pairs(pick(0, 3), 1);
    }
    return {out, deepest_};
  }

 private:
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin() { return pick(0, 1) == 1; }

  std::size_t depth() {
    // Mostly shallow, sometimes over the cap of 8.
    const std::size_t d =
        coin() ? static_cast<std::size_t>(pick(1, 4)) : static_cast<std::size_t>(pick(1, 12));
    deepest_ = std::max(deepest_, d);
    return d;
  }

  std::string part() {
    switch (pick(0, 3)) {
      case 0:
        return "\"q.u.o.t.e.d " + std::to_string(serial_++) + "\"";
      case 1:
        return "'l.i.t " + std::to_string(serial_++) + "'";
      case 2:
        return std::to_string(pick(0, 9));  // bare digits: "1.2" as a key is two parts
      default:
        return std::string("k").append(std::to_string(serial_++));
    }
  }

  std::string spaced_key(std::size_t parts, bool unique_last) {
    std::string out;
    for (std::size_t i = 0; i < parts; ++i) {
      if (i > 0) {
        out += coin() ? "." : " . ";
      }
      out += i + 1 == parts && unique_last ? std::string("u").append(std::to_string(serial_++))
                                           : part();
    }
    return out;
  }

  std::string decoy_comment() { return coin() ? "  # a.b.c.d.e.f.g.h.i.j [x.y] \"q\" 'z' {" : ""; }

  std::string value(int level) {
    switch (pick(0, level > 3 ? 5 : 8)) {
      case 0:
        return "1.5e-3";
      case 1:
        return "1979-05-27T07:32:00.999Z";
      case 2:
        return "\"a.b.c.d.e.f.g.h.i.j \\\" ] } [ {\"";
      case 3:
        return "'x.y.z.w.v.u.t.s.r.q'";
      case 4:
        return "\"\"\"m.u.l.t.i\n[l.i.n.e.s.s.s.s.s.s]\n\"\"\"\"\"";
      case 5:
        return "'''l.i.t.e.r.a.l\n{x.y.z.w.v.u.t.s.r}'''";
      case 6: {
        std::string a = "[";
        const int n = pick(0, 3);
        for (int i = 0; i < n; ++i) {
          a += (i > 0 ? ", " : "") + value(level + 1);
        }
        return a + (n > 0 && coin() ? ",\n]" : "]");
      }
      default: {
        std::string t = "{";
        for (int i = 0, n = pick(0, 2); i < n; ++i) {
          t += (i > 0 ? ", " : " ") + spaced_key(depth(), true) + " = " + value(level + 1);
        }
        return t + " }";
      }
    }
  }

  std::string pairs(int n, int level) {
    std::string out;
    for (int i = 0; i < n; ++i) {
      out += spaced_key(depth(), true) + " = " + value(level) + decoy_comment() + "\n";
    }
    return out;
  }

  std::mt19937_64 rng_;
  std::size_t deepest_ = 0;
  int serial_ = 0;
};

TEST(TomlDepth, TheScannerRefusesExactlyTheDocumentsWithAKeyOverTheCap) {
  TomlGenerator gen(0x544f4d4cu);  // "TOML"
  int refused = 0;
  int passed = 0;
  for (int c = 0; c < 3000; ++c) {
    const auto [text, deepest] = gen.document();
    // The generator writes valid TOML (toml++ takes it whole: no key here
    // is deep enough to trouble it).
    try {
      static_cast<void>(toml::parse(text));
    } catch (const toml::parse_error& e) {
      FAIL() << "case " << c << ": the generator wrote invalid TOML: " << e.description() << "\n"
             << text;
    }
    auto cal = readout_io::parse_calibration(text, "gen.toml");
    const bool depth_error = !cal && cal.error().code == ErrorCode::out_of_range &&
                             cal.error().message.find("parts") != std::string::npos;
    ASSERT_EQ(depth_error, deepest > 8)
        << "case " << c << " (deepest key " << deepest
        << " parts): " << (cal ? std::string("loaded") : cal.error().message) << "\n"
        << text;
    (depth_error ? refused : passed) += 1;
  }
  EXPECT_GT(refused, 500);
  EXPECT_GT(passed, 500);
}

// --- size caps -------------------------------------------------------------

TEST(FileSize, AnEndlessFileIsRefusedAfterItsCapNotReadForEver) {
  auto rig = rigfile::load_rig_file("/dev/zero");
  ASSERT_FALSE(rig);
  EXPECT_EQ(rig.error().code, ErrorCode::out_of_range);
  EXPECT_THAT(rig.error().message, HasSubstr("/dev/zero is larger than 1048576 bytes"));
  auto devices = rigfile::load_rig_devices("/dev/zero");
  ASSERT_FALSE(devices);
  EXPECT_EQ(devices.error().code, ErrorCode::out_of_range);
  auto calibration = readout_io::load_calibration("/dev/zero");
  ASSERT_FALSE(calibration);
  EXPECT_EQ(calibration.error().code, ErrorCode::out_of_range);
  EXPECT_THAT(calibration.error().message, HasSubstr("calibration file /dev/zero is larger"));
  auto profile = drivers::bno055::load_calibration_file("/dev/zero");
  ASSERT_FALSE(profile);
  EXPECT_EQ(profile.error().code, ErrorCode::out_of_range);
  EXPECT_THAT(profile.error().message, HasSubstr("larger than 65536 bytes"));
}

TEST(FileSize, ARigFileOfExactlyOneMebibyteLoadsAndOneByteMoreDoesNot) {
  const TempDir dir;
  std::string text = read_text(kGimbalPath);
  const std::size_t cap = std::size_t{1} << 20U;
  ASSERT_LT(text.size() + 3, cap);
  text += "#" + std::string(cap - text.size() - 2, 'x') + "\n";
  ASSERT_EQ(text.size(), cap);
  auto at_cap = rigfile::load_rig_file(dir.write("at_cap.toml", text));
  EXPECT_TRUE(at_cap) << at_cap.error().message;
  auto over = rigfile::load_rig_file(dir.write("over.toml", text + "\n"));
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().code, ErrorCode::out_of_range);
  EXPECT_THAT(over.error().message, HasSubstr("over.toml is larger than 1048576 bytes"));
  // In memory, the same cap, before the parser.
  auto parsed = rigfile::parse_rig(text + "\n", "mem.toml");
  ASSERT_FALSE(parsed);
  EXPECT_THAT(parsed.error().message, HasSubstr("mem.toml:1: larger than 1048576 bytes"));
}

TEST(FileSize, ABno055ProfileIsAtMost64KiB) {
  const TempDir dir;
  const std::string profile =
      drivers::bno055::format_calibration_file(drivers::bno055::CalibrationProfile{}, {});
  const std::size_t cap = std::size_t{64} << 10U;
  const std::string padded = profile + "#" + std::string(cap - profile.size() - 2, ' ') + "\n";
  ASSERT_EQ(padded.size(), cap);
  EXPECT_TRUE(drivers::bno055::load_calibration_file(dir.write("at_cap.txt", padded)));
  auto over = drivers::bno055::load_calibration_file(dir.write("over.txt", padded + "\n"));
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().code, ErrorCode::out_of_range);
}

}  // namespace
}  // namespace swingspin
