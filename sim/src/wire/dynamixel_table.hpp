// The XL430-W250 control table as the simulated Dynamixel keeps it (an
// internal header of sim/src/wire). ROBOTIS e-Manual, "XL430-W250", Control
// Table of EEPROM Area and of RAM Area: every item's address, size, access,
// initial value and range; "Indirect Address, Indirect Data" for the
// indirect items (168.., 224.., 578.., 634..).
//
// Pure data and pure functions over a servo's table bytes: no servo state,
// no time. Threading: none shared (constants only).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "swingspin/sim/wire/dynamixel_device.hpp"

namespace swingspin::sim::wire::dxl_table {

namespace addr = dynamixel_address;

/// One control table item.
struct Item {
  std::uint16_t address;
  std::uint8_t size;
  bool writable;
  bool is_signed;
  std::int64_t min;
  std::int64_t max;
  std::uint32_t factory;  ///< as stored (two's complement for signed)
};

/// A servo's control table bytes, addresses 0 .. kTableSize - 1. Gaps
/// (addresses no item covers) hold 0 and read 0.
using Table = std::array<std::uint8_t, addr::kTableSize>;

/// The item starting at `address`, or null.
const Item* item_starting_at(std::uint16_t address) noexcept;
/// The item whose bytes include `address`, or null (a gap).
const Item* item_covering(std::uint16_t address) noexcept;
/// Every item, in address order (for factory values and resets).
const Item* items_begin() noexcept;
const Item* items_end() noexcept;

/// EEPROM area: addresses below Torque Enable (64); writable only with
/// torque off.
inline bool in_eeprom(std::uint16_t address) noexcept {
  return address < addr::kTorqueEnable;
}

/// Indirect Data n (1 byte) is the byte at the address Indirect Address n
/// (2 bytes) holds. Indirect Data 1..28 are 224..251 with their addresses
/// at 168..222; 29..56 are 634..661 with theirs at 578..632.
inline constexpr std::size_t kIndirectCount = 28;  ///< in each of the two blocks
/// The Indirect Address item of an Indirect Data byte, or nullopt when
/// `address` is no Indirect Data byte.
std::optional<std::uint16_t> indirect_address_item(std::uint16_t address) noexcept;
/// Indirect Address items take only RAM addresses (64 .. 661).
inline constexpr std::uint16_t kIndirectTargetMin = 64;
inline constexpr std::uint16_t kIndirectTargetMax = addr::kTableSize - 1;

// Little-endian access to the table ------------------------------------------

std::uint32_t get(const Table& t, std::uint16_t address, std::size_t size) noexcept;
void set(Table& t, std::uint16_t address, std::size_t size, std::uint32_t v) noexcept;
std::int64_t as_signed(std::uint32_t raw, std::size_t size) noexcept;
/// The item's value, sign-extended when the item is signed.
std::int64_t value_of(const Table& t, const Item& it) noexcept;
/// A 4-byte signed item (positions).
std::int64_t get_signed4(const Table& t, std::uint16_t address) noexcept;
void set_signed4(Table& t, std::uint16_t address, std::int64_t v) noexcept;

/// Sets every item to its factory value (the indirect addresses to their
/// own defaults: Indirect Address n -> Indirect Data n's neighbour, as the
/// table gives).
void set_factory(Table& t) noexcept;
/// The same for the items at or after `from` (RAM: from = 64).
void set_factory_from(Table& t, std::uint16_t from) noexcept;

/// What Control Table Backup (0x20) stores (e-Manual, Protocol 2.0,
/// "Control Table Backup"): all of EEPROM, the velocity PI and position PID
/// gains, the feedforward gains, Profile Acceleration and Velocity, the
/// Indirect Addresses. True for the bytes of those items.
bool backed_up(std::uint16_t address) noexcept;

/// Operating Mode values an XL430 takes (e-Manual, XL430-W250, Operating
/// Mode(11)): 1 velocity, 3 position, 4 extended position, 16 PWM.
bool operating_mode_supported(std::int64_t mode) noexcept;
/// Modes in which Goal Position drives the servo.
inline bool position_controlled(std::uint8_t mode) noexcept {
  return mode == 3 || mode == 4;
}

}  // namespace swingspin::sim::wire::dxl_table
