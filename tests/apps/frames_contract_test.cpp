// `swingspin frames (every subcommand)` in process (docs/FRAMES_CLI.md), driven
// through frames_request and run_frames with string streams; every answer
// checked against references computed independently of the core
// (frames_support.hpp).
// The contract every subcommand keeps: the output conventions (canonical
// quaternions, degrees), the error objects for bad input, and the framing
// (one answer per line, in order, flushed before the next line is read).
#include <gtest/gtest.h>

#include "frames_support.hpp"

namespace swingspin::cli::frames_test {
namespace {

using testing::HasSubstr;

json decomposed_rotation(std::array<double, 4> q) {
  return answer(FramesOp::decompose, {{"rotation", quaternion_rotation(q)}, {"axis", {1, 0, 0}}})
      .at("rotation");
}

TEST(FramesConventions, QuaternionInputIsNormalised) {
  expect_quaternion_near(decomposed_rotation({2, 0, 0, 0}), {1, 0, 0, 0}, 0.0, "[2,0,0,0]");
  expect_quaternion_near(decomposed_rotation({0, 0, 0, 5}), {0, 0, 0, 1}, 0.0, "[0,0,0,5]");
  expect_quaternion_near(decomposed_rotation({3, 4, 0, 0}), {0.6, 0.8, 0, 0}, 1e-15, "[3,4,0,0]");
  expect_quaternion_near(decomposed_rotation({1e-200, 0, 1e-200, 0}),
                         {1 / kRoot2, 0, 1 / kRoot2, 0}, 1e-15, "tiny");
  expect_quaternion_near(decomposed_rotation({1e300, 0, 1e300, 0}), {1 / kRoot2, 0, 1 / kRoot2, 0},
                         1e-15, "huge");
  // A non-unit quaternion turns vectors as its unit form does (no scaling).
  const json out = answer(FramesOp::rotate, {{"rotation", quaternion_rotation({2, 0, 0, 0})},
                                             {"framed_vector", cylinder(5.0)}});
  expect_vec_near(vec3(out.at("framed_vector").at("E")), {5, 0, 0}, 0.0, "E");
  expect_vec_near(vec3(out.at("framed_vector").at("F2")), {0, 1, 0}, 0.0, "F2");
}

TEST(FramesConventions, NegativeWInputGivesTheCanonicalOutput) {
  expect_quaternion_near(decomposed_rotation({-0.5, -0.5, -0.5, -0.5}), {0.5, 0.5, 0.5, 0.5}, 1e-15,
                         "-(1+i+j+k)/2");
  expect_quaternion_near(decomposed_rotation({-1, 0, 0, 0}), {1, 0, 0, 0}, 0.0, "-1");
  expect_quaternion_near(decomposed_rotation({-3, 0, 4, 0}), {0.6, 0, -0.8, 0}, 1e-15, "-3 + 4j");
  // And -q turns vectors exactly as q does.
  const json out = answer(FramesOp::rotate, {{"rotation", quaternion_rotation({-1, -1, -1, -1})},
                                             {"framed_vector", kStandardFrame}});
  expect_vec_near(vec3(out.at("framed_vector").at("F1")), {0, 1, 0}, kTol, "F1");
  expect_vec_near(vec3(out.at("framed_vector").at("F2")), {0, 0, 1}, kTol, "F2");
}

TEST(FramesConventions, ZeroWUsesTheFirstNonZeroComponentTieRule) {
  expect_quaternion_near(decomposed_rotation({0, -1, 0, 0}), {0, 1, 0, 0}, 0.0, "-i");
  expect_quaternion_near(decomposed_rotation({0, 0, -3, 4}), {0, 0, 0.6, -0.8}, 1e-15, "-3j+4k");
  expect_quaternion_near(decomposed_rotation({0, 0, 3, -4}), {0, 0, 0.6, -0.8}, 1e-15, "3j-4k");
  expect_quaternion_near(decomposed_rotation({0, 0, 0, -2}), {0, 0, 0, 1}, 0.0, "-2k");
  expect_quaternion_near(decomposed_rotation({0, -1, 1, 0}), {0, 1 / kRoot2, -1 / kRoot2, 0}, 1e-15,
                         "-i+j");
  for (const std::array<double, 4>& q :
       {std::array<double, 4>{0, -1, 0, 0}, {-0.0, 0, -3, 4}, {-0.0, -0.0, -0.0, -2}}) {
    expect_canonical(decomposed_rotation(q), "tie");
  }
}

// Walks every key of an answer: every angle is in degrees under a _deg name.
void expect_angles_named_deg(const json& j, const std::string& path) {
  if (j.is_object()) {
    for (const auto& item : j.items()) {
      const std::string& key = item.key();
      if (key.find("angle") != std::string::npos) {
        EXPECT_THAT(key, testing::EndsWith("_deg")) << path << "." << key;
      }
      EXPECT_EQ(key.find("_rad"), std::string::npos) << path << "." << key;
      expect_angles_named_deg(item.value(), path + "." + key);
    }
  } else if (j.is_array()) {
    for (const json& e : j) {
      expect_angles_named_deg(e, path);
    }
  }
}

TEST(FramesConventions, EveryAngleIsInDegreesUnderADegName) {
  const json ratio = answer(FramesOp::ratio, {{"beta", {0, 1, 0}}, {"alpha", {1, 0, 0}}});
  const json decomposed =
      answer(FramesOp::decompose, {{"rotation", axis_angle({1, 1, 0}, 90.0)}, {"axis", {1, 0, 0}}});
  const json solved = answer(FramesOp::solve, {{"from", kStandardFrame}, {"to", kCycledFrame}});
  for (const json* out : {&ratio, &decomposed, &solved}) {
    expect_angles_named_deg(*out, "");
  }
  EXPECT_NEAR(num(ratio, "angle_deg"), 90.0, 1e-12);
  EXPECT_NEAR(num(solved, "angle_deg"), 120.0, 1e-12);
}

// ===========================================================================
// Bad input

struct ErrorCase {
  const char* name;
  FramesOp op;
  const char* line;
  const char* code;
  const char* mention;  ///< a field name the message must contain ("" for none)
};

const ErrorCase kErrorCases[] = {
    // parse
    {"NotJson", FramesOp::ratio, "beta alpha", "parse", ""},
    {"TruncatedJson", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0)", "parse", ""},
    {"ArrayInsteadOfObject", FramesOp::ratio, "[[0,1,0],[1,0,0]]", "parse", ""},
    {"NumberInsteadOfObject", FramesOp::decompose, "42", "parse", ""},
    {"VectorOfTwoNumbers", FramesOp::ratio, R"({"beta": [0,1], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"VectorOfFourNumbers", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0,0,0]})", "parse",
     "alpha"},
    {"StringInsteadOfNumber", FramesOp::ratio, R"({"beta": [0,"1",0], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"NullInsteadOfNumber", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [null,0,0]})", "parse",
     "alpha"},
    {"BoolInsteadOfNumber", FramesOp::ratio, R"({"beta": [true,1,0], "alpha": [1,0,0]})", "parse",
     "beta"},
    {"ObjectInsteadOfVector", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "axis": {"x": 1}})", "parse", "axis"},
    {"MissingAlpha", FramesOp::ratio, R"({"beta": [0,1,0]})", "parse", "alpha"},
    {"MissingFramedVector", FramesOp::rotate, R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}})",
     "parse", "framed_vector"},
    {"MissingFrameVector", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0]}})",
     "parse", "F3"},
    {"MissingAngle", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0]}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "angle_deg"},
    {"MissingTo", FramesOp::solve, R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "to"},
    {"MissingDecomposeAxis", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}})", "parse", "axis"},
    {"UnknownTopLevelField", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [1,0,0], "gamma": 1})",
     "parse", "gamma"},
    {"UnknownFramedVectorField", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1], "F4": [1,1,1]}})",
     "parse", "F4"},
    {"AngleInRadiansName", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_rad": 1}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "angle_rad"},
    {"QuaternionAndAxisBoth", FramesOp::rotate,
     R"({"rotation": {"quaternion": [1,0,0,0], "axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "quaternion"},
    {"QuaternionOfThreeNumbers", FramesOp::decompose,
     R"({"rotation": {"quaternion": [1,0,0]}, "axis": [1,0,0]})", "parse", "quaternion"},
    {"AngleAsString", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": "90"}, "axis": [1,0,0]})", "parse",
     "angle_deg"},
    {"CenterOfTwoNumbers", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "center": [1,2], "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "center"},
    {"FrameVectorAsString", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": "j", "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "parse", "F2"},
    // non_finite
    {"NumberBeyondDoubleInText", FramesOp::ratio, R"({"beta": [1e400,0,0], "alpha": [1,0,0]})",
     "non_finite", ""},
    {"AngleBeyondDoubleInText", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": -1e999}, "axis": [1,0,0]})", "non_finite", ""},
    {"RatioOverflows", FramesOp::ratio, R"({"beta": [1e308,1e308,0], "alpha": [0.5,0,0]})",
     "non_finite", ""},
    {"RotationAboutFarCenterOverflows", FramesOp::rotate,
     R"({"rotation": {"axis": [0,0,1], "angle_deg": 180}, "center": [-1e308,0,0], "framed_vector": {"L": [1e308,0,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "non_finite", ""},
    // zero_length
    {"ZeroQuaternion", FramesOp::rotate,
     R"({"rotation": {"quaternion": [0,0,0,0]}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "quaternion"},
    {"ZeroRotationAxis", FramesOp::rotate,
     R"({"rotation": {"axis": [0,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "axis"},
    {"ZeroAlpha", FramesOp::ratio, R"({"beta": [0,1,0], "alpha": [0,0,0]})", "zero_length",
     "alpha"},
    {"ZeroBeta", FramesOp::ratio, R"({"beta": [0,0,0], "alpha": [1,0,0]})", "zero_length", "beta"},
    {"ZeroDecomposeAxis", FramesOp::decompose,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "axis": [0,0,0]})", "zero_length", "axis"},
    {"ZeroFrameVectorInSolve", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,0,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "F2"},
    {"ZeroFrameVectorInRotate", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [0,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "zero_length", "F1"},
    // coplanar_frame
    {"CoplanarToFrame", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [1,1,0]}})",
     "coplanar_frame", "to"},
    {"CoplanarFramedVector", FramesOp::rotate,
     R"({"rotation": {"axis": [1,0,0], "angle_deg": 9}, "framed_vector": {"F1": [1,2,3], "F2": [0,1,0], "F3": [2,3,6]}})",
     "coplanar_frame", ""},
    // reflection
    {"RightHandedToLeftHanded", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,-1]}})",
     "reflection", ""},
    {"SwappedAxesAreAMirrorImage", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [1,0,0], "F3": [0,0,1]}})",
     "reflection", ""},
    {"LeftHandedToRightHanded", FramesOp::solve,
     R"({"from": {"F1": [2,0,0], "F2": [0,0,1], "F3": [0,1,0]}, "to": {"F1": [2,0,0], "F2": [0,1,0], "F3": [0,0,1]}})",
     "reflection", ""},
    // unknown_axis
    {"AxisF4", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": "F4"})",
     "unknown_axis", "F4"},
    {"AxisAsNumber", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": 2})",
     "unknown_axis", "axis"},
    {"AxisLowerCase", FramesOp::solve,
     R"({"from": {"F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}, "to": {"F1": [0,1,0], "F2": [0,0,1], "F3": [1,0,0]}, "axis": "f1"})",
     "unknown_axis", "f1"},
};

// gtest names a failing case by this rather than by its bytes.
void PrintTo(const ErrorCase& c, std::ostream* os) {
  *os << c.name << ": " << c.line;
}

class FramesBadInput : public testing::TestWithParam<ErrorCase> {};

TEST_P(FramesBadInput, AnswersAnErrorObjectWithCodeMessageAndLine) {
  const ErrorCase& c = GetParam();
  bool ok = true;
  const json out = swingspin::cli::frames_line(c.op, c.line, {}, 7, &ok);
  EXPECT_FALSE(ok);
  ASSERT_TRUE(out.is_object()) << out.dump();
  EXPECT_EQ(out.size(), 1U) << "an error answer carries only \"error\": " << out.dump();
  ASSERT_TRUE(out.contains("error")) << out.dump();
  const json& e = out.at("error");
  EXPECT_EQ(text(e, "code"), c.code) << out.dump();
  const std::string message = text(e, "message");
  EXPECT_FALSE(message.empty());
  EXPECT_THAT(message, HasSubstr(c.mention));
  EXPECT_EQ(integer(e, "line"), 7);
}

INSTANTIATE_TEST_SUITE_P(Cases, FramesBadInput, testing::ValuesIn(kErrorCases),
                         [](const testing::TestParamInfo<ErrorCase>& param_info) {
                           return std::string(param_info.param.name);
                         });

TEST(FramesBadInput, NearOverflowGivesTheRightAnswerOrNonFiniteButNeverGarbage) {
  // The true results here are finite; double arithmetic may overflow on the
  // way. Either answer is acceptable, an infinity (null) or NaN is not.
  const std::string rotate_line =
      R"({"rotation": {"axis": [0,0,1], "angle_deg": 90}, "framed_vector": {"E": [1e308,1e308,0], "F1": [1,0,0], "F2": [0,1,0], "F3": [0,0,1]}})";
  bool ok = false;
  const json rotated = swingspin::cli::frames_line(FramesOp::rotate, rotate_line, {}, 1, &ok);
  if (ok) {
    const Vector3d e = vec3(rotated.at("framed_vector").at("E"));
    EXPECT_NEAR(e.x() / 1e308, -1.0, 1e-12);
    EXPECT_NEAR(e.y() / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(e.z(), 0.0, 1e292);
  } else {
    EXPECT_EQ(text(rotated.at("error"), "code"), "non_finite") << rotated.dump();
  }
  const std::string ratio_line = R"({"beta": [1e308,1e308,0], "alpha": [1,0,0]})";
  const json ratio = swingspin::cli::frames_line(FramesOp::ratio, ratio_line, {}, 1, &ok);
  if (ok) {
    const std::array<double, 4> q = wxyz(ratio.at("quaternion"));
    EXPECT_NEAR(q[0] / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(q[3] / 1e308, 1.0, 1e-12);
    EXPECT_NEAR(num(ratio, "tensor") / 1e308, kRoot2, 1e-12);
    EXPECT_NEAR(num(ratio, "angle_deg"), 45.0, 1e-9);
  } else {
    EXPECT_EQ(text(ratio.at("error"), "code"), "non_finite") << ratio.dump();
  }
}

// ===========================================================================
// Streams: one output line per non-blank input line, in order

const std::string kGoodRatio1 = R"({"beta": [0,1,0], "alpha": [1,0,0]})";
const std::string kGoodRatio2 = R"({"beta": [0,2,0], "alpha": [1,0,0]})";
const std::string kBadRatio = R"({"beta": [0,1], "alpha": [1,0,0]})";

json parse_line(const std::string& line) {
  try {
    return json::parse(line);
  } catch (const json::exception& e) {
    ADD_FAILURE() << "output line is not JSON: " << line << " (" << e.what() << ")";
    return json();
  }
}

TEST(FramesStream, GoodBadGoodGivesThreeAnswersInOrderAndExitOne) {
  const RunResult r =
      run(FramesOp::ratio, kGoodRatio1 + "\n" + kBadRatio + "\n" + kGoodRatio2 + "\n");
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  const json first = parse_line(r.lines[0]);
  const json second = parse_line(r.lines[1]);
  const json third = parse_line(r.lines[2]);
  EXPECT_NEAR(num(first, "tensor"), 1.0, kTol);
  ASSERT_TRUE(second.contains("error")) << r.lines[1];
  EXPECT_EQ(text(second.at("error"), "code"), "parse");
  EXPECT_EQ(integer(second.at("error"), "line"), 2);
  EXPECT_NEAR(num(third, "tensor"), 2.0, kTol);
  EXPECT_FALSE(third.contains("error"));
}

TEST(FramesStream, BlankLinesAreSkippedButCountInLineNumbers) {
  const RunResult r = run(FramesOp::ratio, "\n   \n" + kGoodRatio1 + "\n\t\n" + kBadRatio + "\n\n" +
                                               kGoodRatio2 + "\n\n");
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  EXPECT_NEAR(num(parse_line(r.lines[0]), "tensor"), 1.0, kTol);
  EXPECT_EQ(integer(parse_line(r.lines[1]).at("error"), "line"), 5);
  EXPECT_NEAR(num(parse_line(r.lines[2]), "tensor"), 2.0, kTol);
}

TEST(FramesStream, AllGoodLinesExitZero) {
  const RunResult r =
      run(FramesOp::ratio, kGoodRatio1 + "\n" + kGoodRatio2 + "\n" + kGoodRatio1 + "\n");
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 3U) << r.text;
  for (const std::string& line : r.lines) {
    EXPECT_FALSE(parse_line(line).contains("error")) << line;
  }
}

TEST(FramesStream, EmptyAndBlankOnlyInputExitZeroWithNoOutput) {
  for (const std::string input : {"", "\n", "  \n\t\n\r\n"}) {
    const RunResult r = run(FramesOp::solve, input);
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_EQ(r.text, "");
  }
}

TEST(FramesStream, OneBadLineAmongManyFailsTheRunButNotTheOthers) {
  std::string input;
  for (int i = 0; i < 20; ++i) {
    input +=
        (i == 13 ? std::string("{\"beta\": [0,0,0], \"alpha\": [1,0,0]}") : kGoodRatio2) + "\n";
  }
  const RunResult r = run(FramesOp::ratio, input);
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.lines.size(), 20U);
  for (std::size_t i = 0; i < r.lines.size(); ++i) {
    const json out = parse_line(r.lines[i]);
    if (i == 13) {
      EXPECT_EQ(text(out.at("error"), "code"), "zero_length");
      EXPECT_EQ(integer(out.at("error"), "line"), 14);
    } else {
      EXPECT_NEAR(num(out, "tensor"), 2.0, kTol) << "line " << i + 1;
    }
  }
}

TEST(FramesStream, LastLineWithoutNewlineIsAnswered) {
  const RunResult r = run(FramesOp::ratio, kGoodRatio1 + "\n" + kGoodRatio2);
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 2U);
  EXPECT_NEAR(num(parse_line(r.lines[1]), "tensor"), 2.0, kTol);
  EXPECT_EQ(r.text.back(), '\n');
}

TEST(FramesStream, CrLfLineEndingsAreAccepted) {
  const RunResult r = run(FramesOp::ratio, kGoodRatio1 + "\r\n\r\n" + kGoodRatio2 + "\r\n");
  EXPECT_EQ(r.exit_code, 0);
  ASSERT_EQ(r.lines.size(), 2U) << r.text;
  EXPECT_NEAR(num(parse_line(r.lines[1]), "tensor"), 2.0, kTol);
}

TEST(FramesStream, EverySubcommandAnswersEachLineOnOneLine) {
  const std::string rotate_line =
      json{{"rotation", axis_angle({1, 1, 1}, 120.0)}, {"framed_vector", kStandardFrame}}.dump(
          2);  // pretty-printed input would span lines
  const struct {
    FramesOp op;
    std::string good;
  } cases[] = {
      {FramesOp::rotate,
       json{{"rotation", axis_angle({1, 1, 1}, 120.0)}, {"framed_vector", kStandardFrame}}.dump()},
      {FramesOp::ratio, kGoodRatio1},
      {FramesOp::decompose,
       json{{"rotation", axis_angle({1, 1, 0}, 90.0)}, {"axis", {1, 0, 0}}}.dump()},
      {FramesOp::solve, json{{"from", kStandardFrame}, {"to", kCycledFrame}}.dump()},
  };
  for (const auto& c : cases) {
    const RunResult r = run(c.op, c.good + "\n{oops\n" + c.good + "\n");
    EXPECT_EQ(r.exit_code, 1);
    ASSERT_EQ(r.lines.size(), 3U) << r.text;
    EXPECT_FALSE(parse_line(r.lines[0]).contains("error")) << r.lines[0];
    EXPECT_EQ(text(parse_line(r.lines[1]).at("error"), "code"), "parse");
    EXPECT_EQ(r.lines[0], r.lines[2]);
  }
  // JSON lines means one object per line: a pretty-printed object is not one.
  const RunResult pretty = run(FramesOp::rotate, rotate_line + "\n");
  EXPECT_EQ(pretty.exit_code, 1);
}

// An output buffer that records how many complete lines it held at each flush.
class FlushRecorder : public std::stringbuf {
 public:
  [[nodiscard]] std::size_t lines_flushed() const { return lines_flushed_; }

 protected:
  int sync() override {
    const std::string s = str();
    lines_flushed_ = static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
    return 0;
  }

 private:
  std::size_t lines_flushed_ = 0;
};

// An input buffer that hands out one line per refill and records, at each
// refill, how many answers had been flushed by then.
class LineFeeder : public std::streambuf {
 public:
  LineFeeder(std::vector<std::string> lines, const FlushRecorder& out)
      : lines_(std::move(lines)), out_(out) {}
  [[nodiscard]] const std::vector<std::size_t>& flushed_before_line() const {
    return flushed_before_line_;
  }

 protected:
  int_type underflow() override {
    if (next_ == lines_.size()) {
      return traits_type::eof();
    }
    flushed_before_line_.push_back(out_.lines_flushed());
    current_ = lines_[next_++] + "\n";
    setg(current_.data(), current_.data(), current_.data() + current_.size());
    return traits_type::to_int_type(current_[0]);
  }

 private:
  std::vector<std::string> lines_;
  const FlushRecorder& out_;
  std::size_t next_ = 0;
  std::string current_;
  std::vector<std::size_t> flushed_before_line_;
};

TEST(FramesStream, EachAnswerIsFlushedBeforeTheNextLineIsRead) {
  FlushRecorder out_buf;
  LineFeeder in_buf({kGoodRatio1, kBadRatio, kGoodRatio2}, out_buf);
  std::istream in(&in_buf);
  std::ostream out(&out_buf);
  const int rc = swingspin::cli::run_frames(FramesOp::ratio, in, out, {});
  EXPECT_EQ(rc, 1);
  EXPECT_THAT(in_buf.flushed_before_line(), testing::ElementsAre(0U, 1U, 2U));
  EXPECT_EQ(out_buf.lines_flushed(), 3U);
}

}  // namespace
}  // namespace swingspin::cli::frames_test
