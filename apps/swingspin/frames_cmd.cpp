#include "frames_cmd.hpp"

#include <istream>
#include <ostream>
#include <string>

#include "swingspin/core/angles.hpp"
#include "swingspin/core/frame_solve.hpp"
#include "swingspin/json/core_json.hpp"
#include "swingspin/json/parse_json.hpp"

namespace swingspin::cli {
namespace {

using nlohmann::json;
using swingspin::json::expect_object;
using swingspin::json::frame_from_json;
using swingspin::json::framed_vector_from_json;
using swingspin::json::rotation_from_json;
using swingspin::json::vector_from_json;

Result<json> rotate(const json& req) {
  if (auto s = expect_object(req, {"rotation", "framed_vector", "center"}, ""); !s) {
    return s.error();
  }
  if (!req.contains("rotation") || !req.contains("framed_vector")) {
    return Error{ErrorCode::parse, R"(rotate needs "rotation" and "framed_vector")"};
  }
  auto r = rotation_from_json(req["rotation"], "rotation");
  if (!r) {
    return r.error();
  }
  auto fv = framed_vector_from_json(req["framed_vector"], "framed_vector");
  if (!fv) {
    return fv.error();
  }
  FramedVector out;
  if (req.contains("center")) {
    auto c = vector_from_json(req["center"], "center");
    if (!c) {
      return c.error();
    }
    out = fv->rotated_about(*r, *c);
  } else {
    out = fv->rotated(*r);
  }
  if (!out.L.allFinite() || !out.E.allFinite() || !out.F.matrix().allFinite()) {
    return Error{ErrorCode::non_finite, "the rotated framed vector overflows"};
  }
  return json{{"framed_vector", swingspin::json::framed_vector_json(out)}};
}

Result<json> ratio_of(const json& req) {
  if (auto s = expect_object(req, {"beta", "alpha"}, ""); !s) {
    return s.error();
  }
  if (!req.contains("beta") || !req.contains("alpha")) {
    return Error{ErrorCode::parse, R"(ratio needs "beta" and "alpha")"};
  }
  auto beta = vector_from_json(req["beta"], "beta");
  if (!beta) {
    return beta.error();
  }
  auto alpha = vector_from_json(req["alpha"], "alpha");
  if (!alpha) {
    return alpha.error();
  }
  auto q = ratio(*beta, *alpha);
  if (!q) {
    return q.error();
  }
  const TrigForm t = q->trig_form();
  if (!std::isfinite(t.tensor)) {
    return Error{ErrorCode::non_finite, "the tensor of the ratio overflows"};
  }
  json out{{"quaternion", swingspin::json::quaternion_json(*q)},
           {"tensor", t.tensor},
           {"angle_deg", rad_to_deg(t.angle_rad)}};
  if (t.unit_vector) {
    out["axis"] = swingspin::json::vector_json(*t.unit_vector);
  }
  return out;
}

json split_to_json(const Rotation& r, const SwingSpin& s, const FramesOptions& options) {
  return json{{"rotation", swingspin::json::rotation_json(r)},
              {"swing", swingspin::json::swing_json(s)},
              {"spin", swingspin::json::spin_json(s)},
              {"kind", std::string(to_string(classify(s, options.kind_tolerance_rad)))}};
}

Result<json> decompose_of(const json& req, const FramesOptions& options) {
  if (auto s = expect_object(req, {"rotation", "axis"}, ""); !s) {
    return s.error();
  }
  if (!req.contains("rotation") || !req.contains("axis")) {
    return Error{ErrorCode::parse, R"(decompose needs "rotation" and "axis")"};
  }
  auto r = rotation_from_json(req["rotation"], "rotation");
  if (!r) {
    return r.error();
  }
  auto axis = vector_from_json(req["axis"], "axis");
  if (!axis) {
    return axis.error();
  }
  auto s = decompose(*r, *axis);
  if (!s) {
    return Error{s.error().code, "axis: " + s.error().message};
  }
  return split_to_json(*r, *s, options);
}

Result<json> solve_of(const json& req, const FramesOptions& options) {
  if (auto s = expect_object(req, {"from", "to", "axis"}, ""); !s) {
    return s.error();
  }
  if (!req.contains("from") || !req.contains("to")) {
    return Error{ErrorCode::parse, R"(solve needs "from" and "to" frames)"};
  }
  SolveOptions solve_options;
  if (req.contains("axis")) {
    if (!req["axis"].is_string()) {
      return Error{ErrorCode::unknown_axis, R"(axis must be "F1", "F2" or "F3")"};
    }
    auto axis = parse_frame_axis(req["axis"].get<std::string>());
    if (!axis) {
      return axis.error();
    }
    solve_options.axis = *axis;
  }
  auto from = frame_from_json(req["from"], "from");
  if (!from) {
    return from.error();
  }
  auto to = frame_from_json(req["to"], "to");
  if (!to) {
    return to.error();
  }
  auto solution = solve_frames(*from, *to, solve_options);
  if (!solution) {
    return solution.error();
  }
  json out = split_to_json(solution->rotation, solution->swing_spin, options);
  out["angle_deg"] = rad_to_deg(solution->rotation.angle_rad());
  if (auto axis = solution->rotation.axis()) {
    out["axis"] = swingspin::json::vector_json(*axis);
  }
  out["exact"] = solution->exact;
  out["residual_rms"] = solution->residual_rms;
  out["intermediate"] = swingspin::json::frame_json(solution->intermediate);
  return out;
}

json error_json(const Error& e, std::size_t line_number) {
  return json{
      {"error",
       {{"code", std::string(to_string(e.code))}, {"message", e.message}, {"line", line_number}}}};
}

}  // namespace

Result<json> frames_request(FramesOp op, const json& request, const FramesOptions& options) {
  switch (op) {
    case FramesOp::rotate:
      return rotate(request);
    case FramesOp::ratio:
      return ratio_of(request);
    case FramesOp::decompose:
      return decompose_of(request, options);
    case FramesOp::solve:
      return solve_of(request, options);
  }
  return Error{ErrorCode::parse, "unknown operation"};
}

json frames_line(FramesOp op, std::string_view line, const FramesOptions& options,
                 std::size_t line_number, bool* ok) {
  json request;
  try {
    request = json::parse(line);
  } catch (const json::parse_error& e) {
    *ok = false;
    return error_json(
        Error{ErrorCode::parse, "not valid JSON (at byte " + std::to_string(e.byte) + ")"},
        line_number);
  } catch (const json::out_of_range&) {
    // nlohmann rejects a number beyond the range of a double (e.g. 1e400).
    *ok = false;
    return error_json(Error{ErrorCode::non_finite, "a number is beyond the range of a double"},
                      line_number);
  } catch (const json::exception&) {
    *ok = false;
    return error_json(Error{ErrorCode::parse, "not valid JSON"}, line_number);
  }
  auto answer = frames_request(op, request, options);
  *ok = answer.has_value();
  if (!answer) {
    return error_json(answer.error(), line_number);
  }
  return std::move(answer).value();
}

int run_frames(FramesOp op, std::istream& in, std::ostream& out, const FramesOptions& options) {
  bool all_ok = true;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      continue;
    }
    bool ok = true;
    const json answer = frames_line(op, line, options, line_number, &ok);
    all_ok = all_ok && ok;
    out << answer.dump(-1, ' ', false, json::error_handler_t::replace) << '\n' << std::flush;
  }
  return all_ok ? 0 : 1;
}

}  // namespace swingspin::cli
