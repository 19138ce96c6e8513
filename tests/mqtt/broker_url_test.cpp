// The broker's URL, the credentials and the station's name
// (swingspin/mqtt/broker.hpp), against what a person types.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "swingspin/mqtt/broker.hpp"

namespace swingspin::mqtt {
namespace {

TEST(BrokerUrl, SchemesHostsAndDefaultPorts) {
  auto a = parse_broker_url("mqtt://localhost");
  ASSERT_TRUE(a) << a.error().message;
  EXPECT_FALSE(a->tls);
  EXPECT_EQ(a->host, "localhost");
  EXPECT_EQ(a->port, 1883);
  auto b = parse_broker_url("mqtts://broker.lab.example:8884/");
  ASSERT_TRUE(b) << b.error().message;
  EXPECT_TRUE(b->tls);
  EXPECT_EQ(b->host, "broker.lab.example");
  EXPECT_EQ(b->port, 8884);
  EXPECT_EQ(parse_broker_url("mqtts://h")->port, 8883);
  auto c = parse_broker_url("mqtt://[::1]:1999");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->host, "::1");
  EXPECT_EQ(c->port, 1999);
  EXPECT_EQ(c->url(), "mqtt://[::1]:1999");
  EXPECT_EQ(a->url(), "mqtt://localhost:1883");
}

TEST(BrokerUrl, MistakesAreNamed) {
  struct Case {
    const char* url;
    const char* says;
  };
  for (const Case& c :
       {Case{"tcp://h:1883", "mqtt://"}, Case{"mqtt://", "no host"},
        Case{"mqtt://h:0", "1 to 65535"}, Case{"mqtt://h:70000", "1 to 65535"},
        Case{"mqtt://h:x", "1 to 65535"}, Case{"mqtt://h:", "1 to 65535"},
        Case{"mqtt://u:p@h", "--mqtt-credentials"}, Case{"mqtt://h/topic", "only a host"},
        Case{"mqtt://[::1", "]"}, Case{"mqtt://h st", "character"}}) {
    auto r = parse_broker_url(c.url);
    ASSERT_FALSE(r) << c.url;
    EXPECT_EQ(r.error().message.rfind(std::string("--mqtt ") + c.url, 0), 0U) << r.error().message;
    EXPECT_NE(r.error().message.find(c.says), std::string::npos) << r.error().message;
  }
}

TEST(Credentials, TwoLinesOfAFileOrTheEnvironment) {
  const std::filesystem::path f = std::filesystem::temp_directory_path() / "swingspin-cred-test";
  std::ofstream(f) << "lab1\r\nsecret one\n\n";
  auto c = read_credentials(f.string());
  ASSERT_TRUE(c) << c.error().message;
  ASSERT_TRUE(c->has_value());
  EXPECT_EQ((*c)->username, "lab1");
  EXPECT_EQ((*c)->password, "secret one");
  std::ofstream(f) << "only-a-user\n";
  auto one = read_credentials(f.string());
  ASSERT_FALSE(one);
  EXPECT_NE(one.error().message.find("two lines"), std::string::npos);
  std::ofstream(f) << std::string(5000, 'x');
  EXPECT_FALSE(read_credentials(f.string()));
  std::filesystem::remove(f);
  auto missing = read_credentials(f.string());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find(f.string()), std::string::npos);

  ::unsetenv(kUsernameVariable);
  ::unsetenv(kPasswordVariable);
  auto none = read_credentials("");
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->has_value());
  ::setenv(kUsernameVariable, "viewer", 1);
  ::setenv(kPasswordVariable, "viewpw", 1);
  auto env = read_credentials("");
  ASSERT_TRUE(env && env->has_value());
  EXPECT_EQ((*env)->username, "viewer");
  EXPECT_EQ((*env)->password, "viewpw");
  ::unsetenv(kUsernameVariable);
  ::unsetenv(kPasswordVariable);
}

TEST(StationName, OneTopicLevel) {
  EXPECT_TRUE(check_station_name("bench-1_a"));
  for (const char* bad : {"", "a/b", "+", "#", "a b", "é"}) {
    EXPECT_FALSE(check_station_name(bad)) << bad;
  }
  EXPECT_FALSE(check_station_name(std::string(65, 'a')));
  EXPECT_EQ(station_topic("lab1", "sample"), "swingspin/lab1/sample");
}

}  // namespace
}  // namespace swingspin::mqtt
