// The simulated rig's tick path allocates nothing: SimRig::advance, the
// bus's writes and reads, the model and the sensors, over thousands of
// ticks. Counted by replacing the global operator new for this binary.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>

#include "sim_test_rigs.hpp"
#include "swingspin/sim/sim_rig.hpp"

namespace {

std::size_t g_allocations = 0;

void* counted_alloc(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}

void* counted_aligned_alloc(std::size_t size, std::align_val_t align) {
  ++g_allocations;
  const auto a = static_cast<std::size_t>(align);
  const std::size_t rounded = (size + a - 1) / a * a;
  if (void* p = std::aligned_alloc(a, rounded == 0 ? a : rounded)) {
    return p;
  }
  throw std::bad_alloc();
}

}  // namespace

// NOLINTBEGIN(misc-new-delete-overloads)
void* operator new(std::size_t size) {
  return counted_alloc(size);
}
void* operator new[](std::size_t size) {
  return counted_alloc(size);
}
void* operator new(std::size_t size, std::align_val_t align) {
  return counted_aligned_alloc(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return counted_aligned_alloc(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
// NOLINTEND(misc-new-delete-overloads)

namespace swingspin::sim {
namespace {

TEST(SimRigAllocation, TheCounterSeesAnAllocation) {
  const std::size_t before = g_allocations;
  auto p = std::make_unique<int>(7);
  asm volatile("" : : "g"(p.get()) : "memory");  // keep the allocation
  EXPECT_EQ(g_allocations, before + 1);
}

TEST(SimRigAllocation, TickPathAllocatesNothing) {
  SimConfig config;
  config.imu = typical_imu_config(3);
  config.thorax_imu = typical_imu_config(4);
  auto created = SimRig::create(sim_test::zxy_dynamixel_rig(), config);
  ASSERT_TRUE(created.has_value());
  SimRig& sim = **created;
  ASSERT_TRUE(sim.bus().activate(sim.bus().actual_units()));

  const std::size_t before = g_allocations;
  std::size_t reads = 0;
  for (int tick = 0; tick < 5000; ++tick) {
    const double c = (tick / 100) % 2 == 0 ? 1500.0 : 2600.0;
    (void)sim.bus().write_targets({c, 4096.0 - c, c});
    (void)sim.advance(0.01);
    reads += sim.bus().read_positions().has_value() ? 1U : 0U;
    reads += sim.imu().read().has_value() ? 1U : 0U;
    reads += sim.thorax_imu()->read().has_value() ? 1U : 0U;
    (void)sim.model().humerus();
    sim.clock().sleep_until(sim.clock().now_s() + 0.0013);
  }
  const std::size_t during = g_allocations - before;
  EXPECT_EQ(during, 0U);
  // Every read has a value but the sensors' first (10 ms latency).
  EXPECT_EQ(reads, 3U * 5000U - 2U);
  EXPECT_EQ(sim.bus().rejected_writes(), 0U);
}

}  // namespace
}  // namespace swingspin::sim
