#include "source_cli.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "swingspin/drivers/bno055.hpp"

namespace swingspin::app {

void add_source_options(CLI::App* sub, rig::SourceOptions& o, bool calibrating) {
  sub->add_flag("--hardware", o.hardware,
                "Read the sensor the rig file's [devices.sensor] names: its driver (bno055, hid, "
                "bridge), port, baud, and for a BNO055 its mode, placement and calibration_file; "
                "the options below override them (the command line wins)");
  sub->add_option("--port", o.port,
                  "Read a BNO055 on this serial port: a path, a `swingspin sim` link such as "
                  "/tmp/swingspin-sim-PID/bno055, or usb:VID:PID[:SERIAL]; its baud, mode, "
                  "placement and calibration profile still come from the rig file's "
                  "[devices.sensor] (driver bno055) where not given here");
  sub->add_option("--bridge", o.bridge_port,
                  "Read the firmware bridge's MPU-6050 on this serial port (an Arduino running "
                  "firmware_bridge, or `swingspin sim --firmware`), fused by swingspin's AHRS");
  CLI::Option* hid =
      sub->add_option("--hid", o.hid_arg,
                      "Read a HID orientation sensor: /dev/hidrawN, or without a path the first "
                      "one found")
          ->expected(0, 1);
  sub->add_option("--sternum-port", o.sternum_port,
                  "A second BNO055, on the sternum, on this serial port: the readout then uses "
                  "the two sensors' relative orientation, so the humerothoracic angles stay "
                  "right when the trunk moves (with the humerus sensor on --port, --hid or "
                  "--hardware)");
  CLI::Option* sternum_hid =
      sub->add_option("--sternum-hid", o.sternum_hid_arg,
                      "A second sensor, on the sternum: a HID orientation sensor (/dev/hidrawN, "
                      "or without a path the first one found)")
          ->expected(0, 1);
  sub->add_option("--world-up", o.world_up,
                  "The axis of the sensor's world that points up: y, z or auto (y for the "
                  "simulated rig and the bridge; z for a BNO055, real or `swingspin sim`'s, and "
                  "a HID sensor)")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "y", "z"}));
  sub->add_option("--baud", o.baud,
                  "Serial baud rate of the BNO055 or the bridge (default: the rig file's "
                  "[devices.sensor] baud, else 115200)")
      ->check(CLI::Range(1200, 4000000));
  sub->add_option("--bno055-mode", o.bno055_mode,
                  "BNO055 fusion: ndof (with the magnetometer) or imu (without); default: the "
                  "rig file's [devices.sensor] mode, else ndof")
      ->check(CLI::IsMember({"ndof", "imu"}));
  sub->add_option("--bno055-placement", o.bno055_placement,
                  "BNO055 axis remap written at setup: P0..P7 (datasheet 3.4) or the chip axes "
                  "that become X,Y,Z, e.g. x,-z,y; default: the rig file's placement, else the "
                  "chip's own (P1). Samples are turned back into the chip's own axes, so the "
                  "rig's [sensor] mounting stays that of the chip")
      ->check([](const std::string& text) -> std::string {
        auto remap = drivers::bno055::parse_axis_remap(text);
        return remap ? std::string() : remap.error().message;
      });
  sub->add_option("--bno055-profile", o.bno055_profile,
                  "BNO055 calibration profile to restore at setup (saved by "
                  "--save-bno055-profile); default: the rig file's calibration_file (relative "
                  "to the rig file's folder), else none");
  CLI::Option* save =
      sub->add_option("--save-bno055-profile", o.save_profile_arg,
                      "At the end, save the BNO055's calibration profile to this file (without "
                      "one: the rig file's calibration_file); only once the chip reports itself "
                      "fully calibrated (sys 3), else nothing is written and the exit status "
                      "is 1")
          ->expected(0, 1);

  std::vector<CLI::Option*> sim;
  if (!calibrating) {
    sim.push_back(sub->add_option("--motion", o.sim.motion,
                                  "Simulated rig: the scripted motion, repeated: codman, "
                                  "circumduction, flexion, still, or a sequence file")
                      ->capture_default_str());
  }
  sim.push_back(sub->add_flag("--two-sensors", o.sim.two_sensors,
                              "Simulated rig: a second sensor on the sternum (the readout uses "
                              "the relative orientation)"));
  sim.push_back(sub->add_flag("--raw", o.sim.raw,
                              "Simulated rig: raw accelerometer/gyroscope/magnetometer sensors "
                              "fused by swingspin's AHRS instead of a fused sensor"));
  sim.push_back(sub->add_flag("--typical-errors", o.sim.typical_errors,
                              "Simulated rig: the sensors with typical noise, bias, drift, "
                              "latency and a 3 deg mounting error"));
  sim.push_back(sub->add_option("--mount-error-deg", o.sim.mount_error_deg,
                                "Simulated rig: strap the humerus sensor this far off its "
                                "nominal mounting (about --mount-error-axis)")
                    ->check(CLI::Range(-180.0, 180.0)));
  sim.push_back(sub->add_option("--mount-error-axis", o.mount_error_axis_arg,
                                "Simulated rig: the axis of the mounting error, X Y Z in sensor "
                                "axes (default 1 2 1)")
                    ->expected(3));
  sim.push_back(sub->add_option("--pace", o.sim.pace,
                                "Simulated rig: rig seconds per wall-clock second (0: as fast as "
                                "it goes)")
                    ->capture_default_str()
                    ->check(CLI::Range(0.0, 1000.0)));
  sim.push_back(sub->add_option("--motion-speed-deg-s", o.sim.motion_speed_deg_s,
                                "Simulated rig: the joints' speed for the motion (at most the "
                                "rig's limit)")
                    ->capture_default_str()
                    ->check(CLI::Range(1.0, 1000.0)));
  sim.push_back(sub->add_option("--seed", o.sim.seed, "Simulated rig: seed of the sensor noise")
                    ->capture_default_str());
  sub->parse_complete_callback([&o, hid, sternum_hid, save, sim]() {
    if (hid->count() > 0) {
      o.hid = o.hid_arg;
    }
    if (sternum_hid->count() > 0) {
      o.sternum_hid = o.sternum_hid_arg;
    }
    if (save->count() > 0) {
      o.save_bno055_profile = o.save_profile_arg;
    }
    o.sim_options_given = std::any_of(sim.begin(), sim.end(),
                                      [](const CLI::Option* opt) { return opt->count() > 0; });
    if (o.mount_error_axis_arg.size() == 3) {
      o.sim.mount_error_axis = Eigen::Vector3d(o.mount_error_axis_arg[0], o.mount_error_axis_arg[1],
                                               o.mount_error_axis_arg[2]);
    }
  });
}

}  // namespace swingspin::app
