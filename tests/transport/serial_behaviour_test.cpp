// The serial transport over real pseudo-terminals: what a driver relies on,
// for whichever backend the binary instantiates (serial_behaviour.hpp).
#include "serial_behaviour.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <thread>
#include <vector>

#include "pty_peer.hpp"
#include "support/allocation_counter.hpp"

namespace swingspin::transport_test {

using drivers::IoStatus;
using drivers::SerialOptions;

void SerialOverPty::SetUp() {
  auto pty = sim::wire::Pty::open();
  ASSERT_TRUE(pty) << pty.error().message;
  pty_ = std::move(pty).value();
  port_ = open(pty_.path());
  ASSERT_NE(port_, nullptr);
}

std::unique_ptr<drivers::SerialPort> SerialOverPty::open(const std::string& path, int baud) {
  auto port = drivers::open_serial(SerialOptions{path, baud, GetParam().requested});
  EXPECT_TRUE(port) << (port ? "" : port.error().message);
  if (!port) {
    return nullptr;
  }
  EXPECT_EQ(port.value()->backend(), GetParam().expected);
  return std::move(port).value();
}

namespace {

// Timing rules for this file: these tests run on a loaded shared machine,
// so a call's duration is only ever bounded from below where the API
// guarantees it (a timeout of D cannot report a timeout before D has
// passed). Upper bounds are hang guards far above anything a working call
// needs (kHangGuard_s, or 30 times the timeout at stake): they tell "it
// waited for a timeout it should not have" from "it returned", never fast
// from slow. Order is shown by events (what the far end wrote before the
// call returned), not by elapsed time.
constexpr double kHangGuard_s = 30.0;

// Waits until the port reports `n` bytes waiting (bytes cross a pty through
// the kernel's flip buffer work, not at once).
bool wait_for_input(drivers::SerialPort& port, int n) {
  const double deadline = now_s() + kHangGuard_s;
  while (now_s() < deadline) {
    if (port.input_waiting() >= n) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

}  // namespace

TEST_P(SerialOverPty, WritesReachTheOtherSideUnaltered) {
  // CR, LF, NUL, XON, XOFF, DEL and 0xFF: a cooked or flow-controlled tty
  // would translate or swallow some of these.
  const Bytes sent{0x84, 0x02, 0x70, 0x2E, 0x0D, 0x0A, 0x00, 0x11, 0x13, 0x7F, 0xFF, 0x03};
  const auto w = port_->write(sent, 0.5);
  ASSERT_EQ(w.status, IoStatus::ok);
  EXPECT_EQ(w.bytes, sent.size());
  EXPECT_EQ(master_read(pty_, sent.size(), 1.0), sent);
}

TEST_P(SerialOverPty, ReadsEveryByteValueTheOtherSideSends) {
  Bytes sent(256);
  std::iota(sent.begin(), sent.end(), std::uint8_t{0});
  ASSERT_TRUE(master_write(pty_, sent));
  Bytes got(256);
  const auto r = port_->read(got, 1.0);
  ASSERT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(r.bytes, 256U);
  EXPECT_EQ(got, sent);
}

TEST_P(SerialOverPty, ReadTimesOutWithAShortCountAfterItsTimeout) {
  ASSERT_TRUE(master_write(pty_, Bytes{1, 2, 3}));
  Bytes got(8);
  const double t0 = now_s();
  const auto r = port_->read(got, 0.030);
  const double elapsed = now_s() - t0;
  EXPECT_EQ(r.status, IoStatus::timeout);
  EXPECT_EQ(r.bytes, 3U);
  EXPECT_EQ(Bytes(got.begin(), got.begin() + 3), (Bytes{1, 2, 3}));
  EXPECT_GE(elapsed, 0.030 - 1e-4);
  EXPECT_LT(elapsed, 30 * 0.030) << "hang guard: the timeout was not kept";
}

TEST_P(SerialOverPty, ZeroNegativeAndNaNTimeoutsDoNotWait) {
  // Nothing arrives, so a port that waited at all would wait for ever (a
  // NaN or negative timeout taken as "no limit") or for a timeout of its
  // own: the guard tells either from returning at once.
  Bytes got(4);
  for (const double timeout : {0.0, -1.0, std::nan("")}) {
    const double t0 = now_s();
    const auto r = port_->read(got, timeout);
    EXPECT_EQ(r.status, IoStatus::timeout) << timeout;
    EXPECT_EQ(r.bytes, 0U);
    EXPECT_LT(now_s() - t0, kHangGuard_s) << timeout;
  }
}

TEST_P(SerialOverPty, EmptyReadsAndWritesSucceedWithoutWaiting) {
  // Timeouts of twice the guard: a call that waited for its timeout fails
  // the guard, one that returned at once passes whatever the load.
  const double t0 = now_s();
  EXPECT_EQ(port_->read(std::span<std::uint8_t>{}, 2 * kHangGuard_s).status, IoStatus::ok);
  EXPECT_EQ(port_->write(std::span<const std::uint8_t>{}, 2 * kHangGuard_s).status, IoStatus::ok);
  EXPECT_LT(now_s() - t0, kHangGuard_s);
}

TEST_P(SerialOverPty, ReadDeadlineSpansPartialArrivals) {
  // The timeout runs from the call, whatever arrives meanwhile. Two bytes
  // are in before the call; during it the device sends one more byte every
  // quarter of the timeout until the read returns. A read that restarted
  // its timeout at each partial arrival would never time out: it would
  // return only with its buffer full, once the device had sent all of it.
  // A working read returns at its timeout with what had come. The device
  // paces itself by sleeping, which under load only lengthens the gaps, so
  // filling the buffer takes it at least 64 timeouts: a working read is
  // never mistaken for a restarting one, and a restarting one times out
  // early only when the load stretches a gap beyond the timeout.
  constexpr double kTimeout_s = 0.040;
  constexpr std::size_t kBuffer = 256;
  const auto byte_at = [](std::size_t i) { return static_cast<std::uint8_t>(0xA0 + i * 7); };
  ASSERT_TRUE(master_write(pty_, Bytes{byte_at(0), byte_at(1)}));
  ASSERT_TRUE(wait_for_input(*port_, 2));
  std::atomic<bool> returned{false};
  std::size_t sent = 2;
  std::thread device([&] {
    while (!returned.load() && sent < kBuffer) {
      std::this_thread::sleep_for(std::chrono::duration<double>(kTimeout_s / 4));
      if (!master_write(pty_, Bytes{byte_at(sent)})) {
        return;
      }
      ++sent;
    }
  });
  Bytes got(kBuffer);
  const double t0 = now_s();
  const auto r = port_->read(got, kTimeout_s);
  const double elapsed = now_s() - t0;
  returned.store(true);
  device.join();
  EXPECT_EQ(r.status, IoStatus::timeout);
  EXPECT_GE(r.bytes, 2U);
  EXPECT_LT(r.bytes, kBuffer) << "the read waited for the whole buffer";
  ASSERT_LE(r.bytes, sent);
  for (std::size_t i = 0; i < r.bytes; ++i) {
    EXPECT_EQ(got[i], byte_at(i)) << "byte " << i;
  }
  EXPECT_GE(elapsed, kTimeout_s - 1e-4);
}

TEST_P(SerialOverPty, ReadCompletesAsSoonAsTheLastPieceArrives) {
  // The device sends the eight bytes in two pieces; the read is given a
  // timeout far beyond the hang guard, so returning within the guard means
  // it did not wait for its timeout, and status ok with all eight means it
  // returned only once the last piece was in. The flag, set before the last
  // piece is written, shows the order by the events themselves.
  std::atomic<bool> last_piece_sent{false};
  std::thread device([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    master_write(pty_, Bytes{1, 2, 3});
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    last_piece_sent.store(true);
    master_write(pty_, Bytes{4, 5, 6, 7, 8});
  });
  Bytes got(8);
  const double t0 = now_s();
  const auto r = port_->read(got, 2 * kHangGuard_s);
  const double elapsed = now_s() - t0;
  const bool after_last_piece = last_piece_sent.load();
  device.join();
  EXPECT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(got, (Bytes{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_TRUE(after_last_piece);
  EXPECT_LT(elapsed, kHangGuard_s) << "the read waited for its timeout";
}

TEST_P(SerialOverPty, ReadSomeTakesEverythingAlreadyThereBeyondTheLeast) {
  ASSERT_TRUE(master_write(pty_, Bytes{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  ASSERT_TRUE(wait_for_input(*port_, 10));
  Bytes got(64);
  const auto r = port_->read_some(got, 3, 1.0);
  ASSERT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(r.bytes, 10U) << "all that had arrived, not only the 3 asked for";
  EXPECT_EQ(Bytes(got.begin(), got.begin() + 10), (Bytes{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(port_->input_waiting(), 0);
}

TEST_P(SerialOverPty, ReadSomeNeverTakesMoreThanTheBuffer) {
  ASSERT_TRUE(master_write(pty_, Bytes{1, 2, 3, 4, 5, 6}));
  ASSERT_TRUE(wait_for_input(*port_, 6));
  Bytes got(4);
  const auto r = port_->read_some(got, 2, 1.0);
  ASSERT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(r.bytes, 4U);
  EXPECT_EQ(got, (Bytes{1, 2, 3, 4}));
  EXPECT_EQ(port_->input_waiting(), 2) << "the rest stays for the next read";
}

TEST_P(SerialOverPty, ReadSomeWaitsForTheLeastAndReturnsOnceItIsIn) {
  // 2 bytes, then 3 more; at least 5 of 64. The device sends its last
  // piece only once read_some has returned, so a read_some that waited for
  // more than the least would get nothing more and end at its timeout
  // (far beyond the hang guard) instead of with status ok.
  std::atomic<bool> returned{false};
  std::thread device([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    master_write(pty_, Bytes{1, 2});
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    master_write(pty_, Bytes{3, 4, 5});
    const double give_up = now_s() + 3 * kHangGuard_s;
    while (!returned.load() && now_s() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    master_write(pty_, Bytes{6, 7, 8, 9});
  });
  Bytes got(64);
  const double t0 = now_s();
  const auto r = port_->read_some(got, 5, 2 * kHangGuard_s);
  const double elapsed = now_s() - t0;
  returned.store(true);
  device.join();
  ASSERT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(r.bytes, 5U);
  EXPECT_EQ(Bytes(got.begin(), got.begin() + 5), (Bytes{1, 2, 3, 4, 5}));
  EXPECT_LT(elapsed, kHangGuard_s) << "waited beyond the least for its timeout";
  // The last piece is not lost: it is there for the next read.
  Bytes rest(4);
  ASSERT_EQ(port_->read(rest, kHangGuard_s).status, IoStatus::ok);
  EXPECT_EQ(rest, (Bytes{6, 7, 8, 9}));
}

TEST_P(SerialOverPty, ReadSomeTimesOutWithWhatCameWhenTheLeastDidNot) {
  ASSERT_TRUE(master_write(pty_, Bytes{7, 8}));
  Bytes got(16);
  const double t0 = now_s();
  const auto r = port_->read_some(got, 4, 0.030);
  const double elapsed = now_s() - t0;
  EXPECT_EQ(r.status, IoStatus::timeout);
  EXPECT_EQ(r.bytes, 2U);
  EXPECT_EQ(Bytes(got.begin(), got.begin() + 2), (Bytes{7, 8}));
  EXPECT_GE(elapsed, 0.030 - 1e-4);
  EXPECT_LT(elapsed, 30 * 0.030) << "hang guard: the timeout was not kept";
}

TEST_P(SerialOverPty, ReadSomeOfNothingAtLeastDoesNotWait) {
  Bytes got(8);
  const double t0 = now_s();
  const auto r = port_->read_some(got, 0, 2 * kHangGuard_s);
  EXPECT_EQ(r.status, IoStatus::ok);
  EXPECT_EQ(r.bytes, 0U);
  EXPECT_LT(now_s() - t0, kHangGuard_s) << "waited for its timeout";
}

TEST_P(SerialOverPty, ReadSomeReportsTheOtherSideClosing) {
  pty_.close();
  Bytes got(8);
  const auto r = port_->read_some(got, 2, 0.050);
  EXPECT_EQ(r.status, IoStatus::link_lost);
  EXPECT_TRUE(port_->link_lost());
}

TEST_P(SerialOverPty, WriteThenDrainLeavesNothingUnsent) {
  Bytes sent(1000);
  for (std::size_t i = 0; i < sent.size(); ++i) {
    sent[i] = static_cast<std::uint8_t>(i * 7 + 3);
  }
  ASSERT_EQ(port_->write(sent, 1.0).status, IoStatus::ok);
  EXPECT_EQ(port_->drain().status, IoStatus::ok);
  EXPECT_EQ(master_read(pty_, sent.size(), 1.0), sent);
}

TEST_P(SerialOverPty, WriteTimesOutWhenTheOtherSideStopsReading) {
  // Nobody reads the master while the port writes: the pty's buffers fill
  // and the write stops at its timeout with the count it got through. That
  // count is exact: the far end then reads exactly those bytes, in order,
  // and nothing after them.
  constexpr double kTimeout_s = 0.030;
  Bytes big(1 << 20);
  for (std::size_t i = 0; i < big.size(); ++i) {
    big[i] = static_cast<std::uint8_t>(i * 7 + i / 251);
  }
  const double t0 = now_s();
  const auto w = port_->write(big, kTimeout_s);
  const double elapsed = now_s() - t0;
  EXPECT_EQ(w.status, IoStatus::timeout);
  ASSERT_GT(w.bytes, 0U);
  ASSERT_LT(w.bytes, big.size());
  EXPECT_GE(elapsed, kTimeout_s - 1e-4);
  EXPECT_LT(elapsed, 30 * kTimeout_s) << "hang guard: the timeout was not kept";
  const Bytes arrived = master_read(pty_, w.bytes, kHangGuard_s);
  ASSERT_EQ(arrived.size(), w.bytes);
  EXPECT_TRUE(std::equal(arrived.begin(), arrived.end(), big.begin()))
      << "the far end read other bytes than the first " << w.bytes << " written";
  // A short wait for more: under load it can only miss an extra byte, never
  // report one that is not there.
  EXPECT_TRUE(master_read(pty_, 1, 0.050).empty()) << "more came than the count said";
}

TEST_P(SerialOverPty, InputWaitingCountsBytesNotYetRead) {
  EXPECT_EQ(port_->input_waiting(), 0);
  ASSERT_TRUE(master_write(pty_, Bytes{9, 8, 7, 6, 5, 4, 3}));
  ASSERT_TRUE(wait_for_input(*port_, 7));
  EXPECT_EQ(port_->input_waiting(), 7);
  Bytes got(3);
  ASSERT_EQ(port_->read(got, 0.1).status, IoStatus::ok);
  EXPECT_EQ(port_->input_waiting(), 4);
}

TEST_P(SerialOverPty, FlushInputDiscardsWhatWasWaiting) {
  ASSERT_TRUE(master_write(pty_, Bytes{0xEE, 0x07, 0x00, 0x01, 0x02}));
  ASSERT_TRUE(wait_for_input(*port_, 5));
  port_->flush_input();
  EXPECT_EQ(port_->input_waiting(), 0);
  Bytes got(1);
  EXPECT_EQ(port_->read(got, 0.010).status, IoStatus::timeout);
  // The next reply starts clean.
  ASSERT_TRUE(master_write(pty_, Bytes{0x42}));
  ASSERT_EQ(port_->read(got, 1.0).status, IoStatus::ok);
  EXPECT_EQ(got[0], 0x42);
}

TEST_P(SerialOverPty, OtherSideClosingIsLinkLostOnRead) {
  pty_.close();
  Bytes got(4);
  const auto r = port_->read(got, 0.050);
  EXPECT_EQ(r.status, IoStatus::link_lost);
  EXPECT_EQ(r.bytes, 0U);
  EXPECT_TRUE(port_->link_lost());
  EXPECT_LT(port_->input_waiting(), 0);
  // Latched: every later call says so at once, without waiting for its
  // timeout.
  const double t0 = now_s();
  EXPECT_EQ(port_->read(got, 2 * kHangGuard_s).status, IoStatus::link_lost);
  EXPECT_EQ(port_->write(Bytes{1}, 2 * kHangGuard_s).status, IoStatus::link_lost);
  EXPECT_EQ(port_->drain().status, IoStatus::link_lost);
  EXPECT_LT(now_s() - t0, kHangGuard_s);
}

TEST_P(SerialOverPty, OtherSideClosingMakesInputWaitingNegative) {
  pty_.close();
  EXPECT_LT(port_->input_waiting(), 0);
  EXPECT_TRUE(port_->link_lost());
}

TEST_P(SerialOverPty, OtherSideClosingIsLinkLostOnWrite) {
  pty_.close();
  const auto w = port_->write(Bytes{1, 2, 3}, 0.050);
  EXPECT_EQ(w.status, IoStatus::link_lost);
  EXPECT_TRUE(port_->link_lost());
}

TEST_P(SerialOverPty, BytesReceivedBeforeTheCloseAreNotMistakenForTheLoss) {
  ASSERT_TRUE(master_write(pty_, Bytes{1, 2}));
  ASSERT_TRUE(wait_for_input(*port_, 2));
  Bytes got(2);
  EXPECT_EQ(port_->read(got, 0.1).status, IoStatus::ok);
  EXPECT_FALSE(port_->link_lost());
}

TEST_P(SerialOverPty, OpensThroughAStableLinkAndReconnectsAfterReplug) {
  const std::string link = "/tmp/swingspin-transport-test-" + std::to_string(::getpid()) + "-" +
                           std::string(GetParam().expected);
  auto first = sim::wire::Pty::open(link);
  ASSERT_TRUE(first) << first.error().message;
  auto port = open(link);
  ASSERT_NE(port, nullptr);
  EXPECT_EQ(port->name(), link);
  EXPECT_EQ(port->device_path(), first->slave_path());
  ASSERT_EQ(port->write(Bytes{0x10}, 0.5).status, IoStatus::ok);
  EXPECT_EQ(master_read(*first, 1, 1.0), Bytes{0x10});

  first->close();  // unplug
  Bytes got(1);
  EXPECT_EQ(port->read(got, 0.050).status, IoStatus::link_lost);

  auto second = sim::wire::Pty::open(link);  // replug under the same name
  ASSERT_TRUE(second) << second.error().message;
  auto again = open(link);
  ASSERT_NE(again, nullptr);
  ASSERT_TRUE(master_write(*second, Bytes{0x20}));
  ASSERT_EQ(again->read(got, 1.0).status, IoStatus::ok);
  EXPECT_EQ(got[0], 0x20);
}

TEST_P(SerialOverPty, ASecondOpenOfThePortIsRefusedAsInUse) {
  auto second = drivers::open_serial(SerialOptions{pty_.path(), 115200, GetParam().requested});
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::io);
  EXPECT_NE(second.error().message.find(pty_.slave_path()), std::string::npos)
      << second.error().message;
  EXPECT_NE(second.error().message.find("in use"), std::string::npos) << second.error().message;
}

TEST_P(SerialOverPty, OpensAtTheDynamixelAndMaestroRates) {
  port_.reset();
  for (const int baud : {9600, 57600, 1000000, 4000000}) {
    auto port = open(pty_.path(), baud);
    ASSERT_NE(port, nullptr) << baud;
    EXPECT_EQ(port->baud(), baud);
    ASSERT_EQ(port->write(Bytes{0x5A}, 0.5).status, IoStatus::ok);
    EXPECT_EQ(master_read(pty_, 1, 1.0), Bytes{0x5A});
  }
}

TEST_P(SerialOverPty, ReadWriteDrainAndFlushAllocateNothing) {
  const Bytes request{0xAA, 0x01, 0x20, 0x08};
  const Bytes reply{0xBB, 0x08, 0x00, 0x40, 0, 0, 0, 0, 0, 0};
  Bytes got(reply.size());
  Bytes from_port(request.size());
  std::size_t allocations = 0;
  for (int i = 0; i < 20; ++i) {
    const std::size_t before = control_test::allocation_count();
    const bool wrote = port_->write(request, 0.5).ok();
    const bool drained = port_->drain().ok();
    allocations += control_test::allocation_count() - before;
    ASSERT_TRUE(wrote && drained);
    ASSERT_EQ(master_read(pty_, request.size(), 1.0), request);
    ASSERT_TRUE(master_write(pty_, reply));
    const std::size_t before_read = control_test::allocation_count();
    const auto r = port_->read(got, 1.0);
    const int waiting = port_->input_waiting();
    port_->flush_input();
    const auto t = port_->read(std::span(got).first(1), 0.0);
    allocations += control_test::allocation_count() - before_read;
    ASSERT_EQ(r.status, IoStatus::ok);
    ASSERT_EQ(waiting, 0);
    ASSERT_EQ(t.status, IoStatus::timeout);
    ASSERT_EQ(got, reply);
    ASSERT_TRUE(master_write(pty_, reply));
    const std::size_t before_some = control_test::allocation_count();
    const auto some = port_->read_some(got, 2, 1.0);
    allocations += control_test::allocation_count() - before_some;
    ASSERT_EQ(some.status, IoStatus::ok);
    ASSERT_TRUE(wait_for_input(*port_, static_cast<int>(reply.size() - some.bytes)));
    port_->flush_input();
  }
  EXPECT_EQ(allocations, 0U);
}

TEST_P(SerialOverPty, EightByteRoundTripsComeBackIntactEveryTime) {
  // The exchange every driver benchmark is built on: 8 bytes out through
  // the port, echoed by the far end, read back by the port, 500 times in a
  // row, each round's bytes its own (a stale or shifted byte from an
  // earlier round shows). How long it takes is measured by
  // swingspin_wire_bench (serial_echo8/*, docs/PERFORMANCE.md), not here.
  constexpr int kRounds = 500;
  Bytes out(8);
  Bytes back(8);
  for (int i = 0; i < kRounds; ++i) {
    for (std::size_t k = 0; k < out.size(); ++k) {
      out[k] = static_cast<std::uint8_t>(i * 8 + static_cast<int>(k));
    }
    ASSERT_EQ(port_->write(out, kHangGuard_s).status, IoStatus::ok) << "round " << i;
    const Bytes echoed = master_read(pty_, out.size(), kHangGuard_s);
    ASSERT_EQ(echoed, out) << "round " << i;
    ASSERT_TRUE(master_write(pty_, echoed)) << "round " << i;
    const auto r = port_->read(back, kHangGuard_s);
    ASSERT_EQ(r.status, IoStatus::ok) << "round " << i;
    ASSERT_EQ(r.bytes, back.size()) << "round " << i;
    ASSERT_EQ(back, out) << "round " << i;
  }
  EXPECT_EQ(port_->input_waiting(), 0) << "nothing left over after the last round";
}

}  // namespace swingspin::transport_test
