// A simulated rig on the wire for the end-to-end tests: the shoulder model
// with a servo controller (a simulated Maestro or Dynamixel bus) behind a
// pseudo-terminal with a stable link, opened by the real session code as
// hardware; and the sequences run the way `swingspin drive` runs them.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include <unistd.h>

#include "swingspin/rig/backend.hpp"
#include "swingspin/rig/session.hpp"
#include "swingspin/rigfile/rigfile.hpp"
#include "swingspin/sequence/sequence.hpp"
#include "swingspin/sim/wire/dynamixel_device.hpp"
#include "swingspin/sim/wire/maestro_device.hpp"
#include "swingspin/sim/wire/wire_server.hpp"

namespace swingspin::test {

inline std::string source_path(const std::string& rel) {
  return std::string(SWINGSPIN_SOURCE_DIR) + "/" + rel;
}

inline RigDescription load_rig(const std::string& rel) {
  auto rig = rigfile::load_rig_file(source_path(rel));
  EXPECT_TRUE(rig) << rig.error().message;
  return rig ? *rig : RigDescription{};
}

/// A fresh folder for the links, removed at the end.
class LinkDir {
 public:
  LinkDir() {
    static int n = 0;
    path_ = ::testing::TempDir() + "swingspin-wire-" + std::to_string(::getpid()) + "-" +
            std::to_string(++n);
    std::filesystem::create_directories(path_);
  }
  LinkDir(const LinkDir&) = delete;
  LinkDir& operator=(const LinkDir&) = delete;
  LinkDir(LinkDir&&) = delete;
  LinkDir& operator=(LinkDir&&) = delete;
  ~LinkDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct WireRig {
  std::unique_ptr<sim::wire::WireServer> server;
  sim::wire::DeviceId servos = 0;
  std::string link;
};

/// The rig's servo controller (by its joints' bus kind) on a pty at `link`,
/// the server running at real time.
inline WireRig start_wire_rig(const RigDescription& rig, const std::string& link,
                              bool maestro_crc = false) {
  WireRig w;
  auto sim_rig = sim::SimRig::create(rig);
  EXPECT_TRUE(sim_rig) << sim_rig.error().message;
  auto server = sim::wire::WireServer::create(std::move(sim_rig).value());
  EXPECT_TRUE(server) << server.error().message;
  w.server = std::move(server).value();
  std::unique_ptr<sim::wire::WireDevice> device;
  if (rig.joints[0].servo.bus == BusKind::dynamixel) {
    auto d = sim::wire::DynamixelDevice::create(w.server->rig().bus());
    EXPECT_TRUE(d) << d.error().message;
    device = std::move(d).value();
  } else {
    sim::wire::MaestroDeviceConfig config = sim::wire::maestro_config_for(rig);
    config.crc = maestro_crc;
    auto d = sim::wire::MaestroDevice::create(w.server->rig().bus(), config);
    EXPECT_TRUE(d) << d.error().message;
    device = std::move(d).value();
  }
  auto id = w.server->add_device(std::move(device), link);
  EXPECT_TRUE(id) << id.error().message;
  w.servos = *id;
  w.link = link;
  auto st = w.server->start();
  EXPECT_TRUE(st) << st.error().message;
  return w;
}

/// The sequence's moves run one after another (its waits shortened to
/// `wait_s`, which changes no end pose); the first error stops it.
inline Status run_sequence(swingspin::rig::RigSession& s, const std::string& rel, double wait_s) {
  auto seq = sequence::load_sequence_file(source_path(rel), s.measured_orientation());
  if (!seq) {
    return seq.error();
  }
  for (const sequence::Step& st : seq->steps) {
    if (st.kind == sequence::StepKind::wait) {
      s.hold(wait_s);
      continue;
    }
    auto m = s.move_to(st.target, st.mode);
    if (!m) {
      return Error{m.error().code, "line " + std::to_string(st.line) + ": " + m.error().message};
    }
  }
  return {};
}

}  // namespace swingspin::test
