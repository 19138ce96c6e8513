// Writes the fuzz targets' seed corpora from the project's own examples,
// encoders and device models (the committed tests/fuzz/corpus was made by
// it): `fuzz_make_seeds tests/fuzz/corpus`. The text formats also take the
// project's own folders as seeds directly (rigs/, sequences/, examples/:
// see CMakeLists.txt), so they are not copied here.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/fake_bridge.hpp"
#include "sensor_drivers/hid_test_descriptors.hpp"
#include "sensor_drivers/scripted_chip.hpp"
#include "servo_drivers/fake_dynamixel.hpp"
#include "swingspin/drivers/bno055.hpp"
#include "swingspin/readout_io/calibration_file.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace {

using Bytes = std::vector<std::uint8_t>;
namespace fs = std::filesystem;

fs::path root;

void seed(const std::string& target, const std::string& name, const Bytes& bytes) {
  const fs::path dir = root / target;
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

void seed_text(const std::string& target, const std::string& name, const std::string& text) {
  seed(target, name, Bytes(text.begin(), text.end()));
}

Bytes concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) {
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

/// The corruption-script targets: a clean run (no byte changes anything),
/// and a short pattern that tries every choice once.
void scripts(const std::string& target) {
  seed(target, "clean_256", Bytes(256, 0));
  Bytes every(256);
  for (std::size_t i = 0; i < every.size(); ++i) {
    every[i] = static_cast<std::uint8_t>(i);
  }
  seed(target, "every_byte", every);
}

swingspin::Rotation turn(double x, double y, double z, double deg) {
  return swingspin::Rotation::from_axis_angle(Eigen::Vector3d(x, y, z),
                                              deg * 3.141592653589793 / 180.0)
      .value();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
    return 2;
  }
  root = argv[1];
  using swingspin::servo_test::FakeDynamixelBus;

  // Dynamixel status packets (the e-Manual's Ping and Read statuses, one
  // with stuffing, one with an error).
  seed("dynamixel_status", "ping_status", FakeDynamixelBus::status(1, 0, {0x06, 0x04, 0x26}));
  seed("dynamixel_status", "read_present_position",
       concat({FakeDynamixelBus::status(1, 0, {0x00, 0x08, 0x00, 0x00}),
               FakeDynamixelBus::status(2, 0, {0xFF, 0xFF, 0xFD, 0x00})}));
  seed("dynamixel_status", "error_and_noise",
       concat({Bytes{0xFF, 0x00, 0xFD}, FakeDynamixelBus::status(3, 0x84, {})}));
  for (const char* t :
       {"dynamixel_bus", "maestro_bus", "bridge_bus", "bno055_sensor", "planner_controller"}) {
    scripts(t);
  }
  seed("maestro_reply", "position_1500us", {0x70, 0x17, 0xDC, 0x05, 0x00, 0x00, 0x00, 0x00});
  seed("maestro_reply", "crc_example", {0x00, 0x00, 0x00, 0xAA, 0x01, 0x10, 0x00});

  // BNO055 replies (datasheet 4.7): CHIP_ID, an over-run, a poll block.
  seed("bno055_protocol", "chip_id", {0xBB, 0x01, 0x01, 0xBB, 0x01, 0xA0});
  seed("bno055_protocol", "over_run", {0xEE, 0x07});
  const auto block = swingspin::sensor_test::poll_block({16384, 0, 0, 0});
  seed("bno055_protocol", "poll",
       concat({Bytes{0xBB, 0x1B, 27}, swingspin::sensor_test::poll_reply(block)}));
  swingspin::drivers::bno055::CalibrationProfile profile;
  profile.acc_offset = {-12, 40, 7};
  profile.mag_offset = {-310, 122, -45};
  profile.gyr_offset = {-1, 2, 0};
  profile.acc_radius = 1000;
  profile.mag_radius = 712;
  seed_text("bno055_profile", "profile",
            swingspin::drivers::bno055::format_calibration_file(
                profile, swingspin::drivers::bno055::CalibrationStatus{3, 3, 3, 3}));

  // HID: [report length] descriptor report, for the harness's layout.
  using swingspin::sensor_test::kSensorHub;
  using swingspin::sensor_test::kWindowsOrientation;
  const Bytes windows = swingspin::sensor_test::windows_report(1, 0, 0, 0, 16384);
  seed("hid_report", "windows_orientation",
       concat({Bytes{static_cast<std::uint8_t>(windows.size())}, kWindowsOrientation, windows}));
  const Bytes hub = swingspin::sensor_test::hub_orientation_report(1, 0, 0, 0, 1 << 30);
  seed("hid_report", "sensor_hub",
       concat({Bytes{static_cast<std::uint8_t>(hub.size())}, kSensorHub, hub}));

  // Bridge frames: a Hello, a Status, an Ack and an IMU sample on one line.
  namespace bp = swingspin::bridge;
  std::uint8_t p[bp::kMaxPayload] = {};
  swingspin::bridge_test::FakeBridge fake;
  Bytes line = {0x00};
  auto add = [&](std::uint8_t type, std::uint8_t n) {
    const Bytes f = swingspin::bridge_test::frame_bytes(type, 1, Bytes(p, p + n));
    line.insert(line.end(), f.begin(), f.end());
  };
  add(bp::msg::kHello, bp::pack_hello(fake.hello, p));
  add(bp::msg::kStatus, bp::pack_status(fake.status, p));
  add(bp::msg::kAck, bp::pack_ack(bp::Ack{bp::msg::kSetPulses, 4, bp::result::kOk}, p));
  bp::ImuSample imu{};
  imu.accel[2] = 8192;
  add(bp::msg::kImuSample, bp::pack_imu_sample(imu, p));
  seed("bridge_frame", "hello_status_ack_imu", line);

  // Calibration files: a static calibration, and one with a sternum
  // sensor and the flexion refinement.
  swingspin::SegmentCalibration c;
  c.pose_name = std::string(swingspin::kDefaultPoseName);
  c.mounting.q_humerus_imu = turn(0, 1, 0, 90);
  c.q_world_imu_static = turn(1, 0, 0, 3);
  c.t_start_s = 12.5;
  c.t_end_s = 14.5;
  c.quality.static_samples = 200;
  c.quality.static_duration_s = 2.0;
  c.quality.static_rms_deviation_rad = 0.005;
  c.quality.static_max_deviation_rad = 0.015;
  seed_text("calibration_file", "static",
            swingspin::readout_io::format_calibration(c, "2025-01-31T12:00:00Z"));
  c.mounting.q_thorax_thorax_imu = turn(0, 0, 1, 10);
  c.q_world_thorax_imu_static = turn(0, 0, 1, 12);
  c.quality.thorax_rms_deviation_rad = 0.004;
  c.heading_source = swingspin::HeadingSource::flexion_axis;
  c.quality.flexion =
      swingspin::FlexionFit{Eigen::Vector3d(0, 0, 1), 300, 1.4, 0.007, 0.014, -0.17};
  seed_text("calibration_file", "two_sensors_flexion",
            swingspin::readout_io::format_calibration(c, "2025-01-31T12:00:00Z"));

  // A recording of a few rows, every column group among them.
  const fs::path tmp = fs::temp_directory_path() / "swingspin_seed_recording.csv";
  {
    swingspin::readout_io::RecordingHeader h;
    h.created_utc = "2025-01-31T12:00:00Z";
    h.source = "simulated rig";
    h.calibration = "cal.toml";
    h.mounting = c.mounting;
    auto w = swingspin::readout_io::RecordingWriter::create(tmp.string(), h);
    for (int k = 0; k < 4; ++k) {
      swingspin::readout_io::RecordingRow row;
      row.t_s = 0.01 * k;
      row.q_world_imu = turn(1, 0, 0, 10.0 * k);
      if (k % 2 == 1) {
        row.q_world_thorax_imu = turn(0, 1, 0, 1.0 * k);
        swingspin::RawImuSample raw;
        raw.accel_mps2 = Eigen::Vector3d(0.1, 9.8, 0.2);
        raw.gyro_rad_s = Eigen::Vector3d(0.01, 0.0, -0.02);
        raw.mag_uT = Eigen::Vector3d(20, -40, 5);
        row.raw = raw;
        row.angles = swingspin::readout_io::RecordedAngles{0.1, 0.2, 0.3, 0.2, 0.1};
      }
      static_cast<void>(w->write(row));
    }
    static_cast<void>(w->close());
  }
  std::ifstream in(tmp, std::ios::binary);
  std::ostringstream recording;
  recording << in.rdbuf();
  in.close();
  seed_text("recording", "four_rows", recording.str());
  fs::remove(tmp);

  // A mirror's recording: the model's columns, given and empty.
  {
    swingspin::readout_io::RecordingHeader h;
    h.created_utc = "2025-01-31T12:00:00Z";
    h.source = "simulated student arm";
    h.model_columns = true;
    auto w = swingspin::readout_io::RecordingWriter::create(tmp.string(), h);
    for (int k = 0; k < 3; ++k) {
      swingspin::readout_io::RecordingRow row;
      row.t_s = 0.01 * k;
      row.q_world_imu = turn(1, 0, 0, 10.0 * k);
      row.angles = swingspin::readout_io::RecordedAngles{0.1, 0.2, 0.3, 0.2, 0.1};
      if (k != 1) {
        row.q_thorax_humerus_model = turn(0, 0, 1, 9.0 * k);
      }
      static_cast<void>(w->write(row));
    }
    static_cast<void>(w->close());
  }
  std::ifstream in_model(tmp, std::ios::binary);
  std::ostringstream mirror_recording;
  mirror_recording << in_model.rdbuf();
  in_model.close();
  seed_text("recording", "mirror_model_columns", mirror_recording.str());
  fs::remove(tmp);
  std::printf("seeds written to %s\n", root.c_str());
  return 0;
}
