// `readout --record FILE` and `calibrate -o FILE` keep a file that exists
// (a recording of a lesson, a calibration) unless --force: refused with
// exit status 1 and a message naming the file and --force, the file byte
// for byte as it was; with --force replaced.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "calibrate_cmd.hpp"
#include "parse_readout.hpp"
#include "readout_cmd.hpp"
#include "swingspin/readout_io/recording.hpp"

namespace swingspin::app {
namespace {

class KeepFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("swingspin_keep_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  [[nodiscard]] std::string file(const std::string& name) const { return (dir_ / name).string(); }
  static void write(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }
  static std::string read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path dir_;
};

const std::string kPrecious = "# a recording of the whole lesson, 1200 rows\n";

TEST_F(KeepFiles, ReadoutRecordKeepsAnExistingFileUnlessForced) {
  const std::string path = file("lesson.csv");
  write(path, kPrecious);
  test::Parsed p = test::parse_readout({"--record", path, "--pace", "0", "--duration", "0.5"});
  ASSERT_TRUE(p.ok);
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run_readout(p.options), 1);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("the recording " + path + " exists: not overwritten (--force replaces it"),
            std::string::npos)
      << err;
  EXPECT_EQ(read(path), kPrecious);

  test::Parsed forced =
      test::parse_readout({"--record", path, "--force", "--pace", "0", "--duration", "0.5"});
  ASSERT_TRUE(forced.ok);
  EXPECT_TRUE(forced.options.force);
  EXPECT_EQ(run_readout(forced.options), 0);
  const std::string now = read(path);
  EXPECT_TRUE(now.starts_with("# swingspin recording ")) << now.substr(0, 80);
  EXPECT_EQ(now.find(kPrecious), std::string::npos);
}

// The recording's creation itself refuses (atomically) when asked to keep.
TEST_F(KeepFiles, TheRecordingWriterKeepsAnExistingFileWhenAsked) {
  const std::string path = file("r.csv");
  write(path, kPrecious);
  auto kept = readout_io::RecordingWriter::create(path, {}, false);
  ASSERT_FALSE(kept);
  EXPECT_NE(kept.error().message.find(path + " exists"), std::string::npos);
  EXPECT_EQ(read(path), kPrecious);
  auto fresh = readout_io::RecordingWriter::create(file("new.csv"), {}, false);
  ASSERT_TRUE(fresh) << fresh.error().message;
  ASSERT_TRUE(fresh->close().ok());
  EXPECT_TRUE(read(file("new.csv")).starts_with("# swingspin recording "));
}

TEST_F(KeepFiles, CalibrateKeepsAnExistingFileUnlessForced) {
  const std::string path = file("calibration.toml");
  const std::string before = "# the class's calibration\n";
  write(path, before);
  CalibrateOptions o;
  o.output_path = path;
  o.countdown_s = 0.0;
  o.source.sim.pace = 0.0;
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run_calibrate(o), 1);
  const std::string err = ::testing::internal::GetCapturedStderr();
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(err.find(path + " exists: not overwritten (--force replaces it, or -o another file)"),
            std::string::npos)
      << err;
  // Refused before the procedure: nobody is asked to hold a pose for nothing.
  EXPECT_EQ(out.find("arm hang"), std::string::npos) << out;
  EXPECT_EQ(read(path), before);

  o.force = true;
  ::testing::internal::CaptureStdout();
  EXPECT_EQ(run_calibrate(o), 0);
  const std::string saved = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(saved.find("Saved to " + path), std::string::npos) << saved;
  EXPECT_NE(read(path), before);
}

}  // namespace
}  // namespace swingspin::app
