// Event-stream framing (WHATWG HTML 9.2.5) against byte strings written
// from the specification and a parser written from it (raw_http.hpp), and
// the viewer queue's drop-oldest bound.
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "swingspin/web/event_stream.hpp"
#include "web/raw_http.hpp"

namespace swingspin::web {
namespace {

using namespace std::chrono_literals;
using test::SseParser;

TEST(SseFraming, OneLineOfDataIsOneField) {
  EXPECT_EQ(sse_message(R"({"t_s":1.5})"), "data: {\"t_s\":1.5}\n\n");
  EXPECT_EQ(sse_message(""), "data: \n\n");
}

TEST(SseFraming, NamedEventComesFirst) {
  EXPECT_EQ(sse_message("{}", "heartbeat"), "event: heartbeat\ndata: {}\n\n");
}

TEST(SseFraming, EveryKindOfLineBreakStartsANewDataField) {
  EXPECT_EQ(sse_message("a\nb\r\nc\rd"), "data: a\ndata: b\ndata: c\ndata: d\n\n");
  EXPECT_EQ(sse_message("a\n"), "data: a\ndata: \n\n");
}

TEST(SseFraming, CommentsAndRetry) {
  EXPECT_EQ(sse_comment("alive"), ": alive\n\n");
  EXPECT_EQ(sse_comment("two\nlines"), ": two lines\n\n");
  EXPECT_EQ(sse_retry(1000ms), "retry: 1000\n\n");
}

TEST(SseFraming, ParserGetsBackWhatWasFramed) {
  std::mt19937 rng(7);
  const std::string alphabet = "ab {}\":,\n\r\t:x";
  SseParser parser;
  for (int i = 0; i < 500; ++i) {
    std::string data;
    const int n = static_cast<int>(rng() % 40U);
    for (int k = 0; k < n; ++k) {
      data.push_back(alphabet[rng() % alphabet.size()]);
    }
    // The parser normalises line breaks to LF (9.2.6).
    std::string expected;
    for (std::size_t k = 0; k < data.size(); ++k) {
      if (data[k] == '\r') {
        expected.push_back('\n');
        if (k + 1 < data.size() && data[k + 1] == '\n') {
          ++k;
        }
      } else {
        expected.push_back(data[k]);
      }
    }
    const auto events = parser.feed(sse_message(data, i % 3 == 0 ? "named" : ""));
    ASSERT_EQ(events.size(), 1U) << i;
    EXPECT_EQ(events[0].data, expected) << i;
    EXPECT_EQ(events[0].event, i % 3 == 0 ? "named" : "") << i;
  }
}

TEST(MessageQueue, DropsTheOldestWhenFull) {
  MessageQueue q(3);
  for (int i = 1; i <= 5; ++i) {
    q.push(std::make_shared<const std::string>(std::to_string(i)));
  }
  EXPECT_EQ(q.size(), 3U);
  EXPECT_EQ(q.dropped(), 2U);
  std::vector<MessageQueue::Message> out;
  EXPECT_EQ(q.wait_pop_all(out, std::chrono::steady_clock::now()), MessageQueue::Wait::messages);
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(*out[0], "3");
  EXPECT_EQ(*out[2], "5");
  EXPECT_EQ(q.size(), 0U);
}

TEST(MessageQueue, WaitEndsAtTheDeadline) {
  MessageQueue q(4);
  std::vector<MessageQueue::Message> out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(q.wait_pop_all(out, t0 + 50ms), MessageQueue::Wait::timeout);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 50ms);
  EXPECT_LT(waited, 30 * 50ms) << "hang guard: the deadline was not kept";
  EXPECT_TRUE(out.empty());
}

TEST(MessageQueue, PushWakesAWaitingConsumer) {
  MessageQueue q(4);
  std::thread producer([&] {
    std::this_thread::sleep_for(20ms);
    q.push(std::make_shared<const std::string>("x"));
  });
  std::vector<MessageQueue::Message> out;
  const auto t0 = std::chrono::steady_clock::now();
  // Woken by the push: status messages, long before the deadline (a wait
  // that slept to its deadline would fail the hang guard, whatever the load).
  EXPECT_EQ(q.wait_pop_all(out, t0 + 60s), MessageQueue::Wait::messages);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 30s);
  producer.join();
  ASSERT_EQ(out.size(), 1U);
}

TEST(MessageQueue, CloseDeliversWhatIsQueuedThenSaysClosed) {
  MessageQueue q(4);
  q.push(std::make_shared<const std::string>("last"));
  q.close();
  q.push(std::make_shared<const std::string>("ignored"));
  std::vector<MessageQueue::Message> out;
  const auto far = std::chrono::steady_clock::now() + 5s;
  EXPECT_EQ(q.wait_pop_all(out, far), MessageQueue::Wait::messages);
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(*out[0], "last");
  EXPECT_EQ(q.wait_pop_all(out, far), MessageQueue::Wait::closed);
}

TEST(MessageQueue, CloseWakesAWaitingConsumer) {
  MessageQueue q(4);
  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    q.close();
  });
  std::vector<MessageQueue::Message> out;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(q.wait_pop_all(out, t0 + 60s), MessageQueue::Wait::closed);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 30s);
  closer.join();
}

}  // namespace
}  // namespace swingspin::web
