#include "swingspin/rig/motions.hpp"

#include <string>
#include <utility>
#include <vector>

#include "swingspin/core/angles.hpp"
#include "swingspin/rig/data.hpp"

namespace swingspin::rig {
namespace {

/// A sequence of moves, each followed by its wait (a wait holds the move's
/// target), numbered as the lines of the sequence file they would be.
sequence::Sequence moves_and_waits(std::string name, std::string description,
                                   const std::vector<std::pair<Rotation, double>>& moves,
                                   const std::vector<std::string>& texts) {
  sequence::Sequence s;
  s.name = std::move(name);
  s.description = std::move(description);
  for (std::size_t i = 0; i < moves.size(); ++i) {
    sequence::Step move;
    move.kind = sequence::StepKind::move;
    move.target = moves[i].first.canonical();
    move.mode = PlanMode::swing_then_spin;
    move.text = texts[i];
    move.line = s.steps.size() + 1;
    s.steps.push_back(move);
    sequence::Step wait;
    wait.kind = sequence::StepKind::wait;
    wait.target = move.target;
    wait.wait_s = moves[i].second;
    wait.text = "wait";
    wait.line = s.steps.size() + 1;
    s.steps.push_back(wait);
  }
  return s;
}

}  // namespace

Result<sequence::Sequence> load_motion(const std::string& name, const Rotation& start) {
  if (name == "still") {
    return moves_and_waits("Still", "The arm hangs at the side.", {{Rotation::identity(), 1.0}},
                           {"home"});
  }
  if (name == "codman" || name == "circumduction" || name == "flexion") {
    return sequence::load_sequence_file(data_path("sequences") + "/" + name + ".seq", start);
  }
  auto seq = sequence::load_sequence_file(name, start);
  if (!seq && seq.error().code == ErrorCode::not_found) {
    return Error{ErrorCode::not_found, "--motion " + name + ": neither a built-in motion (" +
                                           std::string(kBuiltInMotions) +
                                           ") nor a readable sequence file (" +
                                           seq.error().message + ")"};
  }
  return seq;
}

sequence::Sequence calibration_motion(RigAction action, const Rotation& start) {
  if (action == RigAction::hold_reference) {
    return moves_and_waits("The reference pose", "The arm hanging, palm in.",
                           {{Rotation::identity(), 0.3}}, {"home"});
  }
  // Forward flexion: the arm swung forwards about the thorax's Z axis (a
  // unit axis: from_axis_angle cannot fail).
  const Rotation flexed =
      Rotation::from_axis_angle(Eigen::Vector3d::UnitZ(), deg_to_rad(90.0)).value() * start;
  return moves_and_waits("Functional flexion", "Forward flexion to 90 deg and back.",
                         {{flexed, 0.2}, {Rotation::identity(), 0.3}}, {"swing 0 0 1 90", "home"});
}

}  // namespace swingspin::rig
