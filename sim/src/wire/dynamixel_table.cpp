// The XL430-W250 control table (ROBOTIS e-Manual, "XL430-W250": Control
// Table of EEPROM Area, Control Table of RAM Area; ranges as it gives them).
#include "dynamixel_table.hpp"

#include <algorithm>

namespace swingspin::sim::wire::dxl_table {
namespace {

constexpr std::uint32_t kInputVoltage = 120;  // 12.0 V in 0.1 V
constexpr std::uint32_t kTemperatureC = 30;

// The fixed items, in address order.
constexpr Item kFixed[] = {
    {0, 2, false, false, 0, 65535, 1060},                   // Model Number
    {2, 4, false, false, 0, 0xFFFFFFFF, 0},                 // Model Information
    {6, 1, false, false, 0, 255, 46},                       // Firmware Version
    {7, 1, true, false, 0, 252, 1},                         // ID
    {8, 1, true, false, 0, 7, 1},                           // Baud Rate
    {9, 1, true, false, 0, 254, 250},                       // Return Delay Time
    {10, 1, true, false, 0, 13, 0},                         // Drive Mode
    {11, 1, true, false, 0, 16, 3},                         // Operating Mode (values: below)
    {12, 1, true, false, 0, 255, 255},                      // Secondary (Shadow) ID
    {13, 1, true, false, 2, 2, 2},                          // Protocol Type (2.0 only here)
    {20, 4, true, true, -1044479, 1044479, 0},              // Homing Offset
    {24, 4, true, false, 0, 1023, 10},                      // Moving Threshold
    {31, 1, true, false, 0, 100, 72},                       // Temperature Limit
    {32, 2, true, false, 60, 140, 140},                     // Max Voltage Limit
    {34, 2, true, false, 60, 140, 60},                      // Min Voltage Limit
    {36, 2, true, false, 0, 885, 885},                      // PWM Limit
    {44, 4, true, false, 0, 1023, 265},                     // Velocity Limit
    {48, 4, true, false, 0, 4095, 4095},                    // Max Position Limit
    {52, 4, true, false, 0, 4095, 0},                       // Min Position Limit
    {60, 1, true, false, 0, 3, 0},                          // Startup Configuration
    {63, 1, true, false, 0, 255, 0x34},                     // Shutdown
    {64, 1, true, false, 0, 1, 0},                          // Torque Enable
    {65, 1, true, false, 0, 1, 0},                          // LED
    {68, 1, true, false, 0, 2, 2},                          // Status Return Level
    {69, 1, false, false, 0, 1, 0},                         // Registered Instruction
    {70, 1, false, false, 0, 255, 0},                       // Hardware Error Status
    {76, 2, true, false, 0, 16383, 1000},                   // Velocity I Gain
    {78, 2, true, false, 0, 16383, 100},                    // Velocity P Gain
    {80, 2, true, false, 0, 16383, 4000},                   // Position D Gain
    {82, 2, true, false, 0, 16383, 0},                      // Position I Gain
    {84, 2, true, false, 0, 16383, 640},                    // Position P Gain
    {88, 2, true, false, 0, 16383, 0},                      // Feedforward 2nd Gain
    {90, 2, true, false, 0, 16383, 0},                      // Feedforward 1st Gain
    {98, 1, true, false, 0, 127, 0},                        // Bus Watchdog (-1: tripped)
    {100, 2, true, true, -885, 885, 885},                   // Goal PWM (+-PWM Limit)
    {104, 4, true, true, -1023, 1023, 0},                   // Goal Velocity (+-Velocity Limit)
    {108, 4, true, false, 0, 32767, 0},                     // Profile Acceleration
    {112, 4, true, false, 0, 32767, 0},                     // Profile Velocity
    {116, 4, true, true, -1048575, 1048575, 0},             // Goal Position
    {120, 2, false, false, 0, 32767, 0},                    // Realtime Tick
    {122, 1, false, false, 0, 1, 0},                        // Moving
    {123, 1, false, false, 0, 255, 0},                      // Moving Status
    {124, 2, false, true, -885, 885, 0},                    // Present PWM
    {126, 2, false, true, -1000, 1000, 0},                  // Present Load
    {128, 4, false, true, -1023, 1023, 0},                  // Present Velocity
    {132, 4, false, true, -2147483648LL, 2147483647LL, 0},  // Present Position
    {136, 4, false, true, -2147483648LL, 2147483647LL, 0},  // Velocity Trajectory
    {140, 4, false, true, -2147483648LL, 2147483647LL, 0},  // Position Trajectory
    {144, 2, false, false, 0, 65535, kInputVoltage},        // Present Input Voltage
    {146, 1, false, false, 0, 255, kTemperatureC},          // Present Temperature
    {147, 1, false, false, 0, 1, 0},                        // Backup Ready
};

constexpr std::size_t kFixedCount = std::size(kFixed);
constexpr std::size_t kItemCount = kFixedCount + 4 * kIndirectCount;

// The fixed items, then the four indirect blocks (28 addresses of 2 bytes,
// 28 data bytes, twice), sorted by address.
constexpr std::array<Item, kItemCount> make_items() {
  std::array<Item, kItemCount> out{};
  std::size_t n = 0;
  for (const Item& it : kFixed) {
    out[n++] = it;
  }
  const std::uint16_t address_block[2] = {addr::kIndirectAddress1, addr::kIndirectAddress29};
  const std::uint16_t data_block[2] = {addr::kIndirectData1, addr::kIndirectData29};
  for (std::size_t b = 0; b < 2; ++b) {
    for (std::size_t i = 0; i < kIndirectCount; ++i) {
      const auto a = static_cast<std::uint16_t>(address_block[b] + 2 * i);
      const auto d = static_cast<std::uint16_t>(data_block[b] + i);
      out[n++] = Item{a, 2, true, false, kIndirectTargetMin, kIndirectTargetMax, d};
    }
    for (std::size_t i = 0; i < kIndirectCount; ++i) {
      const auto d = static_cast<std::uint16_t>(data_block[b] + i);
      out[n++] = Item{d, 1, true, false, 0, 255, 0};
    }
  }
  // Insertion sort (constexpr): the blocks interleave with nothing, but
  // keep the invariant explicit.
  for (std::size_t i = 1; i < n; ++i) {
    for (std::size_t j = i; j > 0 && out[j - 1].address > out[j].address; --j) {
      const Item t = out[j];
      out[j] = out[j - 1];
      out[j - 1] = t;
    }
  }
  return out;
}

constexpr std::array<Item, kItemCount> kItems = make_items();

static_assert(kItems.back().address == addr::kTableSize - 1, "the table ends at Indirect Data 56");

}  // namespace

const Item* items_begin() noexcept {
  return kItems.data();
}

const Item* items_end() noexcept {
  return kItems.data() + kItems.size();
}

const Item* item_covering(std::uint16_t address) noexcept {
  // The last item starting at or before the address.
  const auto* it = std::upper_bound(items_begin(), items_end(), address,
                                    [](std::uint16_t a, const Item& i) { return a < i.address; });
  if (it == items_begin()) {
    return nullptr;
  }
  --it;
  return address < it->address + it->size ? it : nullptr;
}

const Item* item_starting_at(std::uint16_t address) noexcept {
  const Item* it = item_covering(address);
  return it != nullptr && it->address == address ? it : nullptr;
}

std::optional<std::uint16_t> indirect_address_item(std::uint16_t address) noexcept {
  if (address >= addr::kIndirectData1 && address < addr::kIndirectData1 + kIndirectCount) {
    return static_cast<std::uint16_t>(addr::kIndirectAddress1 +
                                      2 * (address - addr::kIndirectData1));
  }
  if (address >= addr::kIndirectData29 && address < addr::kIndirectData29 + kIndirectCount) {
    return static_cast<std::uint16_t>(addr::kIndirectAddress29 +
                                      2 * (address - addr::kIndirectData29));
  }
  return std::nullopt;
}

std::uint32_t get(const Table& t, std::uint16_t address, std::size_t size) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < size; ++i) {
    v |= static_cast<std::uint32_t>(t[address + i]) << (8U * i);
  }
  return v;
}

void set(Table& t, std::uint16_t address, std::size_t size, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < size; ++i) {
    t[address + i] = static_cast<std::uint8_t>((v >> (8U * i)) & 0xFFU);
  }
}

std::int64_t as_signed(std::uint32_t raw, std::size_t size) noexcept {
  if (size == 4) {
    return static_cast<std::int32_t>(raw);
  }
  if (size == 2) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(raw));
  }
  return static_cast<std::int8_t>(static_cast<std::uint8_t>(raw));
}

std::int64_t value_of(const Table& t, const Item& it) noexcept {
  const std::uint32_t raw = get(t, it.address, it.size);
  return it.is_signed ? as_signed(raw, it.size) : static_cast<std::int64_t>(raw);
}

std::int64_t get_signed4(const Table& t, std::uint16_t address) noexcept {
  return as_signed(get(t, address, 4), 4);
}

void set_signed4(Table& t, std::uint16_t address, std::int64_t v) noexcept {
  set(t, address, 4, static_cast<std::uint32_t>(static_cast<std::int32_t>(v)));
}

void set_factory_from(Table& t, std::uint16_t from) noexcept {
  for (const Item& it : kItems) {
    if (it.address >= from) {
      set(t, it.address, it.size, it.factory);
    }
  }
}

void set_factory(Table& t) noexcept {
  t.fill(0);
  set_factory_from(t, 0);
}

bool backed_up(std::uint16_t address) noexcept {
  if (in_eeprom(address)) {
    return true;
  }
  const bool gains = address >= addr::kVelocityIGain && address < addr::kVelocityIGain + 16;
  const bool profiles =
      address >= addr::kProfileAcceleration && address < addr::kProfileVelocity + 4;
  const bool indirect = (address >= addr::kIndirectAddress1 && address < addr::kIndirectData1) ||
                        (address >= addr::kIndirectAddress29 && address < addr::kIndirectData29);
  return gains || profiles || indirect;
}

bool operating_mode_supported(std::int64_t mode) noexcept {
  return mode == 1 || mode == 3 || mode == 4 || mode == 16;
}

}  // namespace swingspin::sim::wire::dxl_table
