// The BNO055 protocol as pure functions, against byte vectors written from
// datasheet BST-BNO055-DS000: section 4.7 (UART requests and replies),
// 3.6.5.5 (quaternion, 2^14 LSB), 4.3.54/58/59 (CALIB_STAT, SYS_STATUS,
// SYS_ERR), 3.6.1 (UNIT_SEL), 3.4 (axis remap, placements P0..P7 checked
// against rotation matrices derived by hand from the table), 3.6.4 (the
// calibration profile) and the profile's text file.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "swingspin/drivers/bno055.hpp"

namespace swingspin::drivers::bno055 {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(std::span<const std::uint8_t> s) {
  return {s.begin(), s.end()};
}

TEST(Bno055Protocol, ReadRequestIsStartByteReadCommandRegisterLength) {
  EXPECT_EQ(bytes_of(encode_read(reg::chip_id, 1)), (Bytes{0xAA, 0x01, 0x00, 0x01}));
  EXPECT_EQ(bytes_of(encode_read(reg::qua, 8)), (Bytes{0xAA, 0x01, 0x20, 0x08}));
  EXPECT_EQ(bytes_of(encode_read(0x00, 128)), (Bytes{0xAA, 0x01, 0x00, 0x80}));
}

TEST(Bno055Protocol, WriteRequestCarriesLengthAndData) {
  const std::array<std::uint8_t, 1> ndof{0x0C};
  EXPECT_EQ(bytes_of(encode_write(reg::opr_mode, ndof).span()),
            (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x0C}));
  const std::array<std::uint8_t, 2> map{0x21, 0x04};
  EXPECT_EQ(bytes_of(encode_write(reg::axis_map_config, map).span()),
            (Bytes{0xAA, 0x00, 0x41, 0x02, 0x21, 0x04}));
}

TEST(Bno055Protocol, DatasheetQuaternionExampleIsIdentity) {
  // docs/HARDWARE.md / section 3.6.5.5: BB 08 00 40 00 00 00 00 00 00.
  const Bytes reply{0xBB, 0x08, 0x00, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
  const ReadReply r = decode_read_reply(reply, 8);
  ASSERT_EQ(r.kind, ReadReply::Kind::data);
  ASSERT_EQ(r.data.size(), 8U);
  const RawQuaternion q = decode_quaternion(std::span<const std::uint8_t, 8>(r.data.data(), 8));
  EXPECT_EQ(q.w, 16384);
  const std::array<double, 4> wxyz = quaternion_wxyz(q);
  EXPECT_EQ(wxyz, (std::array<double, 4>{1.0, 0.0, 0.0, 0.0}));
  const std::optional<Rotation> rot = quaternion_rotation(q);
  ASSERT_TRUE(rot.has_value());
  EXPECT_TRUE(rot->is_near(Rotation::identity(), 1e-15));
}

TEST(Bno055Protocol, QuaternionComponentsAreSignedLittleEndian) {
  // w = -0.5 (0xE000), x = 0.5 (0x2000), y = -0.5, z = 0.5.
  const std::array<std::uint8_t, 8> b{0x00, 0xE0, 0x00, 0x20, 0x00, 0xE0, 0x00, 0x20};
  const RawQuaternion q = decode_quaternion(b);
  EXPECT_EQ(q.w, -8192);
  EXPECT_EQ(q.x, 8192);
  EXPECT_EQ(q.y, -8192);
  EXPECT_EQ(q.z, 8192);
  EXPECT_EQ(quaternion_wxyz(q), (std::array<double, 4>{-0.5, 0.5, -0.5, 0.5}));
  // 0x7FFF and 0x8000 are the extremes.
  const std::array<std::uint8_t, 8> ext{0xFF, 0x7F, 0x00, 0x80, 0x01, 0x00, 0xFF, 0xFF};
  const RawQuaternion e = decode_quaternion(ext);
  EXPECT_EQ(e.w, 32767);
  EXPECT_EQ(e.x, -32768);
  EXPECT_EQ(e.y, 1);
  EXPECT_EQ(e.z, -1);
}

TEST(Bno055Protocol, ZeroAndGarbageQuaternionsAreNoRotation) {
  EXPECT_FALSE(quaternion_rotation({0, 0, 0, 0}).has_value()) << "all zeros: no fusion output";
  EXPECT_FALSE(quaternion_rotation({32767, 32767, 0, 0}).has_value()) << "norm 2.83";
  EXPECT_FALSE(quaternion_rotation({16384 / 2, 0, 0, 0}).has_value()) << "norm 0.5";
  // Rounding to 2^-14 keeps the norm within the tolerance: 30 deg about x.
  const std::optional<Rotation> r = quaternion_rotation({15826, 4240, 0, 0});
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->angle_rad(), M_PI / 6.0, 2e-4);
  EXPECT_NEAR(r->eigen().norm(), 1.0, 1e-15);
}

TEST(Bno055Protocol, StatusRepliesDecodeByName) {
  const std::array<std::pair<std::uint8_t, std::string_view>, 10> table{{
      {0x01, "write_success"},
      {0x02, "read_fail"},
      {0x03, "write_fail"},
      {0x04, "invalid_address"},
      {0x05, "write_disabled"},
      {0x06, "wrong_start_byte"},
      {0x07, "bus_over_run"},
      {0x08, "max_length"},
      {0x09, "min_length"},
      {0x0A, "receive_character_timeout"},
  }};
  for (const auto& [code, name] : table) {
    const ReplyHeader h = decode_reply_header(0xEE, code);
    ASSERT_EQ(h.kind, ReplyHeader::Kind::status) << int{code};
    EXPECT_EQ(static_cast<std::uint8_t>(h.status), code);
    EXPECT_EQ(to_string(h.status), name);
  }
  EXPECT_TRUE(is_transient(UartStatus::bus_over_run));
  EXPECT_TRUE(is_transient(UartStatus::receive_character_timeout));
  EXPECT_TRUE(is_transient(UartStatus::wrong_start_byte));
  EXPECT_FALSE(is_transient(UartStatus::invalid_address));
  EXPECT_FALSE(is_transient(UartStatus::write_fail));
}

TEST(Bno055Protocol, MalformedRepliesAreRecognised) {
  EXPECT_EQ(decode_reply_header(0x55, 0x01).kind, ReplyHeader::Kind::malformed);
  EXPECT_EQ(decode_reply_header(0xEE, 0x00).kind, ReplyHeader::Kind::malformed);
  EXPECT_EQ(decode_reply_header(0xEE, 0x0B).kind, ReplyHeader::Kind::malformed);
  EXPECT_EQ(decode_reply_header(0xBB, 0x00).kind, ReplyHeader::Kind::malformed);
  EXPECT_EQ(decode_reply_header(0xBB, 0x81).kind, ReplyHeader::Kind::malformed);
  const ReplyHeader d = decode_reply_header(0xBB, 0x16);
  EXPECT_EQ(d.kind, ReplyHeader::Kind::data);
  EXPECT_EQ(d.length, 22U);

  EXPECT_EQ(decode_read_reply(Bytes{0xBB, 0x02, 0xA0, 0x00}, 1).kind, ReadReply::Kind::malformed)
      << "a length other than requested";
  EXPECT_EQ(decode_read_reply(Bytes{0xBB, 0x02, 0xA0}, 2).kind, ReadReply::Kind::incomplete);
  EXPECT_EQ(decode_read_reply(Bytes{0xBB}, 2).kind, ReadReply::Kind::incomplete);
  EXPECT_EQ(decode_read_reply(Bytes{0xEE, 0x01}, 1).kind, ReadReply::Kind::malformed)
      << "a read is never answered write-success";
  const ReadReply s = decode_read_reply(Bytes{0xEE, 0x07}, 27);
  EXPECT_EQ(s.kind, ReadReply::Kind::status);
  EXPECT_EQ(s.status, UartStatus::bus_over_run);
}

TEST(Bno055Protocol, CalibStatSplitsIntoFourTwoBitFields) {
  EXPECT_EQ(decode_calib_stat(0xFF), (CalibrationStatus{3, 3, 3, 3}));
  EXPECT_EQ(decode_calib_stat(0x00), (CalibrationStatus{0, 0, 0, 0}));
  // 11 10 01 00: sys 3, gyr 2, acc 1, mag 0.
  EXPECT_EQ(decode_calib_stat(0xE4), (CalibrationStatus{3, 2, 1, 0}));
  EXPECT_EQ(decode_calib_stat(0x1B), (CalibrationStatus{0, 1, 2, 3}));
}

TEST(Bno055Protocol, SysStatusAndSysErrDecode) {
  EXPECT_EQ(decode_sys_status(5), SystemStatus::fusion_running);
  EXPECT_EQ(decode_sys_status(0), SystemStatus::idle);
  EXPECT_EQ(decode_sys_status(1), SystemStatus::system_error);
  EXPECT_FALSE(decode_sys_status(7).has_value());
  EXPECT_EQ(to_string(SystemStatus::fusion_running), "sensor fusion algorithm running");
  EXPECT_EQ(describe_sys_err(0x0A), "sensor configuration error");
  EXPECT_EQ(describe_sys_err(0x03), "self test result failed");
  EXPECT_EQ(describe_sys_err(0x42), "unknown error code");
}

TEST(Bno055Protocol, UnitSelBits) {
  EXPECT_EQ(encode_unit_sel(UnitSelection{}), 0x06) << "m/s^2, rad/s, rad, Celsius, Windows";
  EXPECT_EQ(encode_unit_sel({true, true, true, true, true}), 0x97);
  EXPECT_EQ(encode_unit_sel({false, false, false, false, false}), 0x00);
  EXPECT_EQ(encode_unit_sel({false, false, false, false, true}), 0x80) << "the reset value";
}

TEST(Bno055Protocol, ModeSwitchDelaysFollowTable36) {
  EXPECT_EQ(mode_switch_delay_s(OperatingMode::config, OperatingMode::ndof), 0.007);
  EXPECT_EQ(mode_switch_delay_s(OperatingMode::config, OperatingMode::imu), 0.007);
  EXPECT_EQ(mode_switch_delay_s(OperatingMode::ndof, OperatingMode::config), 0.019);
  EXPECT_EQ(mode_switch_delay_s(OperatingMode::ndof, OperatingMode::ndof), 0.0);
  EXPECT_EQ(to_string(OperatingMode::ndof), "NDOF");
}

// Hand-derived matrices of the placements (Table 3-8): column i is the
// remapped axis i in chip coordinates; AXIS_MAP_CONFIG field i names the chip
// axis, AXIS_MAP_SIGN bit 2-i its sign.
Eigen::Matrix3d cols(const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
  Eigen::Matrix3d m;
  m << x, y, z;
  return m;
}

TEST(Bno055Protocol, PlacementsEncodeToTheDatasheetTable) {
  const std::array<std::pair<Placement, AxisRemapRegisters>, 8> table{{
      {Placement::p0, {0x21, 0x04}},
      {Placement::p1, {0x24, 0x00}},
      {Placement::p2, {0x24, 0x06}},
      {Placement::p3, {0x21, 0x02}},
      {Placement::p4, {0x24, 0x03}},
      {Placement::p5, {0x21, 0x01}},
      {Placement::p6, {0x21, 0x07}},
      {Placement::p7, {0x24, 0x05}},
  }};
  for (const auto& [p, regs] : table) {
    EXPECT_EQ(placement_registers(p), regs);
    const Result<AxisRemapRegisters> enc = encode_axis_remap(placement_remap(p));
    ASSERT_TRUE(enc.has_value()) << "every placement is a proper rotation";
    EXPECT_EQ(*enc, regs);
    EXPECT_NEAR(remap_rotation(placement_remap(p)).matrix().determinant(), 1.0, 1e-12);
  }
  const Eigen::Vector3d ex = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d ey = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  // P0: X' = -y, Y' = x, Z' = z (a -90 deg turn about z).
  EXPECT_TRUE(remap_rotation(placement_remap(Placement::p0)).matrix().isApprox(cols(-ey, ex, ez)));
  // P2: X' = -x, Y' = -y, Z' = z (180 deg about z).
  EXPECT_TRUE(remap_rotation(placement_remap(Placement::p2)).matrix().isApprox(cols(-ex, -ey, ez)));
  // P6: X' = -y, Y' = -x, Z' = -z.
  EXPECT_TRUE(
      remap_rotation(placement_remap(Placement::p6)).matrix().isApprox(cols(-ey, -ex, -ez)));
  EXPECT_TRUE(remap_rotation(AxisRemap{}).matrix().isApprox(Eigen::Matrix3d::Identity()));
}

TEST(Bno055Protocol, RemapsThatAreNoRotationAreRejected) {
  AxisRemap twice;
  twice.y = {Axis::x, false};
  const auto a = encode_axis_remap(twice);
  ASSERT_FALSE(a.has_value());
  EXPECT_EQ(a.error().code, ErrorCode::out_of_range);
  EXPECT_NE(a.error().message.find("x,x,z"), std::string::npos) << a.error().message;

  AxisRemap mirrored;
  mirrored.x.negative = true;
  const auto b = encode_axis_remap(mirrored);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().code, ErrorCode::reflection);
  EXPECT_NE(b.error().message.find("left-handed"), std::string::npos);
}

TEST(Bno055Protocol, RegistersDecodeBackAndInvalidOnesAreRefused) {
  const auto p3 = decode_axis_remap({0x21, 0x02});
  ASSERT_TRUE(p3.has_value());
  EXPECT_EQ(p3->x, (SignedAxis{Axis::y, false}));
  EXPECT_EQ(p3->y, (SignedAxis{Axis::x, true}));
  EXPECT_EQ(p3->z, (SignedAxis{Axis::z, false}));
  EXPECT_FALSE(decode_axis_remap({0x27, 0x00}).has_value()) << "field value 3";
  EXPECT_FALSE(decode_axis_remap({0x00, 0x00}).has_value()) << "x three times";
}

TEST(Bno055Protocol, RemapsParseFromPlacementsAndSignedAxes) {
  const auto p5 = parse_axis_remap("p5");
  ASSERT_TRUE(p5.has_value());
  EXPECT_EQ(*p5, placement_remap(Placement::p5));
  const auto r = parse_axis_remap(" x , -Z, +y ");
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->x, (SignedAxis{Axis::x, false}));
  EXPECT_EQ(r->y, (SignedAxis{Axis::z, true}));
  EXPECT_EQ(r->z, (SignedAxis{Axis::y, false}));
  const auto regs = encode_axis_remap(*r);
  ASSERT_TRUE(regs.has_value());
  EXPECT_EQ(*regs, (AxisRemapRegisters{0x18, 0x02}));  // x=0, y=2, z=1; Y negative
  EXPECT_EQ(format_axis_remap(*r), "x,-z,y");

  EXPECT_EQ(parse_axis_remap("x,y").error().code, ErrorCode::parse);
  EXPECT_EQ(parse_axis_remap("x,y,z,x").error().code, ErrorCode::parse);
  EXPECT_EQ(parse_axis_remap("x,y,w").error().code, ErrorCode::parse);
  EXPECT_EQ(parse_axis_remap("P8").error().code, ErrorCode::parse);
  EXPECT_EQ(parse_axis_remap("x,x,z").error().code, ErrorCode::out_of_range);
  EXPECT_EQ(parse_axis_remap("-x,y,z").error().code, ErrorCode::reflection);
  EXPECT_NE(parse_axis_remap("x,y,w").error().message.find("item 3 ('w')"), std::string::npos);
}

TEST(Bno055Protocol, ProfileBytesAreLittleEndianInRegisterOrder) {
  const CalibrationProfile p{{-10, 28, -30}, {331, -100, 560}, {-2, 1, 0}, 1000, 812};
  const std::array<std::uint8_t, 22> expected{0xF6, 0xFF, 0x1C, 0x00, 0xE2, 0xFF, 0x4B, 0x01,
                                              0x9C, 0xFF, 0x30, 0x02, 0xFE, 0xFF, 0x01, 0x00,
                                              0x00, 0x00, 0xE8, 0x03, 0x2C, 0x03};
  EXPECT_EQ(encode_profile(p), expected);
  EXPECT_EQ(decode_profile(expected), p);
}

TEST(Bno055CalibrationFile, FormatsAndParsesBack) {
  const CalibrationProfile p{{-10, 28, -30}, {331, -100, 560}, {-2, 1, 0}, 1000, 812};
  const std::string text = format_calibration_file(p, CalibrationStatus{3, 3, 2, 1});
  EXPECT_NE(text.find("# CALIB_STAT at save: sys 3 gyr 3 acc 2 mag 1\n"), std::string::npos);
  EXPECT_NE(text.find("\nacc_offset -10 28 -30\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nmag_radius 812\n"), std::string::npos) << text;
  const auto back = parse_calibration_file(text, "cal.txt");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(*back, p);
}

TEST(Bno055CalibrationFile, KeysInAnyOrderWithCommentsAndCrlf) {
  const auto p = parse_calibration_file(
      "# saved by hand\r\n\r\nformat bno055-calibration-1\r\nmag_radius 5\r\n"
      "gyr_offset 1 2 3 # trailing words are not comments\r\n",
      "x");
  ASSERT_FALSE(p.has_value()) << "a trailing comment is extra values";
  const auto q = parse_calibration_file(
      "# saved by hand\r\n\r\nformat bno055-calibration-1\r\nmag_radius 5\r\n"
      "gyr_offset 1 2 3\r\nacc_radius -4\r\n\tacc_offset 0 0 0\r\nmag_offset -32768 0 32767\r\n",
      "x");
  ASSERT_TRUE(q.has_value()) << q.error().message;
  EXPECT_EQ(q->mag_radius, 5);
  EXPECT_EQ(q->acc_radius, -4);
  EXPECT_EQ(q->mag_offset, (std::array<std::int16_t, 3>{-32768, 0, 32767}));
}

TEST(Bno055CalibrationFile, ErrorsNameTheLineAndWhat) {
  const std::string head = "format bno055-calibration-1\n";
  const std::string full =
      "acc_offset 0 0 0\nmag_offset 0 0 0\ngyr_offset 0 0 0\n"
      "acc_radius 0\nmag_radius 0\n";
  const auto message = [](const std::string& text) {
    const auto r = parse_calibration_file(text, "cal.txt");
    return r ? std::string("(parsed)") : r.error().message;
  };
  EXPECT_EQ(message(""), "cal.txt: empty (no 'format bno055-calibration-1' line)");
  EXPECT_EQ(message("acc_offset 1 2 3\n"),
            "cal.txt line 1: expected 'format bno055-calibration-1' before any data (is this a "
            "BNO055 calibration file?)");
  EXPECT_EQ(message(head + "acc_offset 1 2\n"),
            "cal.txt line 2: acc_offset needs 3 integer(s), got 2");
  EXPECT_EQ(message(head + "acc_offset 1 2 40000\n"),
            "cal.txt line 2: acc_offset value 3 (40000) is outside the signed 16-bit range");
  EXPECT_EQ(message(head + "acc_offset 1 two 3\n"),
            "cal.txt line 2: acc_offset value 2 ('two') is not an integer");
  EXPECT_EQ(message(head + "# c\nspin 3\n"),
            "cal.txt line 3: unknown key 'spin' (expected acc_offset, mag_offset, gyr_offset, "
            "acc_radius, mag_radius)");
  EXPECT_EQ(message(head + full + "acc_radius 1\n"),
            "cal.txt line 7: acc_radius given again (first on line 5)");
  EXPECT_EQ(message(head + "acc_offset 0 0 0\nacc_radius 3\n"),
            "cal.txt: missing mag_offset, gyr_offset, mag_radius");
  EXPECT_EQ(message(head + full), "(parsed)");
}

TEST(Bno055CalibrationFile, LoadingAMissingFileIsAnIoError) {
  const auto r = load_calibration_file("/nonexistent/dir/cal.txt");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::io);
  EXPECT_NE(r.error().message.find("/nonexistent/dir/cal.txt"), std::string::npos);
}

}  // namespace
}  // namespace swingspin::drivers::bno055
