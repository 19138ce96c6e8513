// Another station's samples as a sample source (`readout --mqtt URL --from
// STATION`; docs/MQTT.md): the sensor's orientations as the station
// published them (q_world_imu, and q_world_thorax_imu with a sternum
// sensor), read into this machine's readout with its own rig file and
// calibration, like a sensor on a local port.
//
// What the station's retained status says (its world's vertical, a
// thorax sensor, its rate) is read first: opening waits for it. Staleness:
// the station's own (its sensor went stale), or no sample for 3 of the
// station's periods, or the station offline (its last will) or the broker
// lost; those last two are a lost link (DeviceFault::link_lost), which the
// client retries by itself. Time: t_s is the station's; now_s() is the last
// sample's t_s plus the local time since it arrived. Latency: each sample's
// age_s as delivered (SourceSample::age_s) is the station's age when it
// sent it plus the transit, measured from its "utc" against this machine's
// clock when the two agree (a transit from 0 to 2 s; on one machine or
// with NTP); else the transit is unknown and not counted.
//
// Payloads are parsed strictly (parse_remote_sample, fuzzed): a message
// that is not a sample is counted and skipped, never used.
//
// Threading: the client's thread receives into a bounded queue (1024; a
// full queue drops its oldest, counted); poll() and status() from the
// loop's thread.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "swingspin/core/result.hpp"
#include "swingspin/mqtt/broker.hpp"
#include "swingspin/rig/source.hpp"

namespace swingspin::mqtt {

struct RemoteSourceOptions {
  BrokerAddress broker;
  std::optional<Credentials> credentials;
  std::string ca_file;
  std::string station;  ///< the one to read (--from)
  /// How long opening waits for the broker and the station's status.
  double open_wait_s = 10.0;
};

/// One sample message as received.
struct RemoteSample {
  rig::SourceSample sample;
  bool stale = false;  ///< the station said its sensor was stale
  double age_s = 0.0;  ///< the station's age of the sample when sent
  /// When the station sent it ("utc", seconds since 1970 UTC), if it said.
  std::optional<double> utc_s;
};

/// Parses "2026-12-23T21:08:21.123Z" (what utc_now() writes: UTC, the
/// milliseconds optional) into seconds since 1970; none when malformed.
std::optional<double> parse_utc(std::string_view text);

/// Parses a swingspin/<station>/sample payload: an object with a finite
/// t_s, a unit q_world_imu [w, x, y, z] and optionally q_world_thorax_imu,
/// stale, age_s, utc, sensor_calibration. Errors (parse) name the field.
Result<RemoteSample> parse_remote_sample(std::string_view payload);

/// What a station's retained status says about its sensor.
struct RemoteStatus {
  bool online = false;
  Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ();
  bool thorax_sensor = false;
  double rate_hz = 0.0;  ///< 0: not said
  std::string source;    ///< the station's description of its sensor
};

/// Parses a swingspin/<station>/status payload (state online/offline;
/// up_world [x,y,z] unit; thorax_sensor; rate_hz; source).
Result<RemoteStatus> parse_remote_status(std::string_view payload);

/// Connects, subscribes to the station's sample and status topics and
/// waits for its status. Errors: a refused login (device_config), no such
/// station on the broker or the broker not answering within open_wait_s
/// (not_found / timeout, naming the station and the broker), a station
/// that is offline (invalid_state).
Result<std::unique_ptr<rig::SampleSource>> open_remote_source(const RemoteSourceOptions& options);

}  // namespace swingspin::mqtt
