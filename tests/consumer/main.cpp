// A program that uses the installed swingspin package: it loads an
// installed rig file, opens a simulated rig session on it, moves the arm to
// an ISB target (plane of elevation, elevation, axial rotation in degrees,
// from the command line) and prints where the rig reached, measured on the
// simulated rig after settling. The test that builds it checks the printed
// pose against the target it gave.
//
//   swingspin_consumer PLANE_DEG ELEVATION_DEG AXIAL_DEG [RIG_FILE]
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <string>

#include "swingspin/core/isb.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rigfile.hpp"

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

bool parse_deg(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::cerr << "usage: swingspin_consumer PLANE_DEG ELEVATION_DEG AXIAL_DEG [RIG_FILE]\n";
    return 2;
  }
  double plane_deg = 0.0;
  double elevation_deg = 0.0;
  double axial_deg = 0.0;
  if (!parse_deg(argv[1], plane_deg) || !parse_deg(argv[2], elevation_deg) ||
      !parse_deg(argv[3], axial_deg)) {
    std::cerr << "swingspin_consumer: the target is three numbers in degrees (ISB plane, "
                 "elevation, axial)\n";
    return 2;
  }
  const std::string rig_path = argc == 5 ? argv[4] : SWINGSPIN_CONSUMER_RIG;

  auto rig = swingspin::rigfile::load_rig_file(rig_path);
  if (!rig) {
    std::cerr << "swingspin_consumer: " << rig.error().message << "\n";
    return 1;
  }
  auto session = swingspin::rig::RigSession::open_simulated(*rig, {});
  if (!session) {
    std::cerr << "swingspin_consumer: " << session.error().message << "\n";
    return 1;
  }
  const swingspin::Rotation target = swingspin::rotation_from_isb(
      plane_deg / kDegPerRad, elevation_deg / kDegPerRad, axial_deg / kDegPerRad);
  auto moved = (*session)->move_to(target, swingspin::PlanMode::swing_then_spin);
  if (!moved) {
    std::cerr << "swingspin_consumer: " << moved.error().message << "\n";
    return 1;
  }
  const swingspin::IsbAngles reached = swingspin::isb_from_rotation(moved->reached);
  std::cout << std::fixed << std::setprecision(3) << "rig " << rig_path << "\n"
            << "reached plane_deg " << reached.plane_rad * kDegPerRad << " elevation_deg "
            << reached.elevation_rad * kDegPerRad << " axial_deg " << reached.axial_rad * kDegPerRad
            << "\n";
  return 0;
}
