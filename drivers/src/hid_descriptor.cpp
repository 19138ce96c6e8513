// HID report descriptor parser (HID 1.11 section 6.2.2; see
// hid_descriptor.hpp).
#include "swingspin/drivers/hid_descriptor.hpp"

#include <algorithm>
#include <string>

namespace swingspin::drivers::hid {
namespace {

// HID 1.11 6.2.2.2: item prefix bits 1:0 size, 3:2 type, 7:4 tag.
enum class ItemType : std::uint8_t { main = 0, global = 1, local = 2, reserved = 3 };
constexpr std::uint8_t kLongItemPrefix = 0xFE;
constexpr std::size_t kMaxReportBytes = 8192;
constexpr std::uint32_t kMaxValueBits = 256;
constexpr std::size_t kMaxPushDepth = 32;
constexpr std::size_t kMaxCollectionDepth = 64;

std::string at(std::size_t offset) {
  return "HID report descriptor byte " + std::to_string(offset);
}

std::string hex(std::uint32_t v, int digits) {
  static constexpr std::string_view kDigits = "0123456789ABCDEF";
  std::string s = "0x";
  for (int d = digits - 1; d >= 0; --d) {
    s += kDigits[(v >> (4U * static_cast<unsigned>(d))) & 0xFU];
  }
  return s;
}

std::string usage_text(std::uint32_t u) {
  return hex(usage_page_of(u), 2) + ":" + hex(usage_id_of(u), 4);
}

struct Globals {
  std::uint16_t usage_page = 0;
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  std::uint32_t logical_max_raw = 0;
  std::size_t logical_max_size = 0;
  int unit_exponent = 0;
  std::uint32_t unit = 0;
  std::uint32_t report_size = 0;
  std::uint8_t report_id = 0;
  std::uint32_t report_count = 0;
};

// A local usage as declared; pages are resolved at the main item (HID
// 6.2.2.8: a usage of fewer than 4 bytes takes the current Usage Page).
struct LocalUsage {
  std::uint32_t first = 0;
  bool first_extended = false;
  std::uint32_t last = 0;
  bool last_extended = false;
};

struct Locals {
  std::vector<LocalUsage> usages;
  std::optional<std::pair<std::uint32_t, bool>>
      pending_min;  ///< Usage Minimum awaiting its Maximum
  std::size_t pending_min_offset = 0;
};

std::int64_t sign_extend(std::uint32_t v, std::size_t size) noexcept {
  switch (size) {
    case 1:
      return static_cast<std::int8_t>(static_cast<std::uint8_t>(v));
    case 2:
      return static_cast<std::int16_t>(static_cast<std::uint16_t>(v));
    case 4:
      return static_cast<std::int32_t>(v);
    default:
      return 0;
  }
}

std::uint32_t resolve(std::uint32_t value, bool extended, std::uint16_t page) noexcept {
  return extended ? value : usage(page, static_cast<std::uint16_t>(value & 0xFFFFU));
}

}  // namespace

int unit_exponent_of(std::uint32_t item_data) noexcept {
  const int nibble = static_cast<int>(item_data & 0x0FU);
  return nibble < 8 ? nibble : nibble - 16;
}

std::uint64_t ReportField::usage_count() const noexcept {
  std::uint64_t n = 0;
  for (const UsageRange& r : usages) {
    n += static_cast<std::uint64_t>(r.last - r.first) + 1;
  }
  return n;
}

std::optional<std::uint32_t> ReportField::usage_at(std::uint64_t i) const noexcept {
  if (usages.empty()) {
    return std::nullopt;
  }
  for (const UsageRange& r : usages) {
    const std::uint64_t n = static_cast<std::uint64_t>(r.last - r.first) + 1;
    if (i < n) {
      return static_cast<std::uint32_t>(r.first + i);
    }
    i -= n;
  }
  return usages.back().last;
}

std::size_t ReportDescriptor::report_bytes(ReportKind kind, std::uint8_t report_id) const noexcept {
  std::uint64_t bits = 0;
  for (const ReportField& f : fields) {
    if (f.kind == kind && f.report_id == report_id) {
      bits = std::max<std::uint64_t>(bits, static_cast<std::uint64_t>(f.bit_offset) +
                                               static_cast<std::uint64_t>(f.bit_size) * f.count);
    }
  }
  return static_cast<std::size_t>((bits + 7) / 8);
}

bool ReportDescriptor::is_within(std::size_t index, std::size_t ancestor) const noexcept {
  std::size_t c = index;
  // Parents always come before their children: the walk ends.
  for (std::size_t steps = 0; steps <= collections.size(); ++steps) {
    if (c == ancestor) {
      return true;
    }
    if (c >= collections.size() || !collections[c].parent.has_value()) {
      return false;
    }
    c = collections[c].parent.value_or(c);
  }
  return false;
}

Result<ReportDescriptor> parse_report_descriptor(std::span<const std::uint8_t> bytes) {
  ReportDescriptor d;
  Globals g;
  std::vector<Globals> pushed;
  Locals locals;
  std::vector<std::size_t> open;  // collection indices
  // Running bit offsets per (kind, report id).
  std::array<std::array<std::uint32_t, 256>, 3> offsets{};

  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t item_at = pos;
    const std::uint8_t prefix = bytes[pos];
    if (prefix == kLongItemPrefix) {
      // 6.2.2.3: FE, bDataSize, bLongItemTag, data. No long item tags are
      // defined: skip.
      if (pos + 3 > bytes.size()) {
        return Error{ErrorCode::parse, at(item_at) + ": long item (0xFE) truncated: its header " +
                                           "needs 3 bytes, " + std::to_string(bytes.size() - pos) +
                                           " remain"};
      }
      const std::size_t size = bytes[pos + 1];
      if (pos + 3 + size > bytes.size()) {
        return Error{ErrorCode::parse, at(item_at) + ": long item (0xFE) declares " +
                                           std::to_string(size) + " data bytes, " +
                                           std::to_string(bytes.size() - pos - 3) + " remain"};
      }
      pos += 3 + size;
      continue;
    }
    const std::size_t size_code = prefix & 0x03U;
    const std::size_t size = size_code == 3 ? 4 : size_code;
    const auto type = static_cast<ItemType>((prefix >> 2U) & 0x03U);
    const unsigned tag = prefix >> 4U;
    if (pos + 1 + size > bytes.size()) {
      return Error{ErrorCode::parse, at(item_at) + ": item " + hex(prefix, 2) + " needs " +
                                         std::to_string(size) + " data byte(s), " +
                                         std::to_string(bytes.size() - pos - 1) + " remain"};
    }
    std::uint32_t data = 0;
    for (std::size_t i = 0; i < size; ++i) {
      data |= static_cast<std::uint32_t>(bytes[pos + 1 + i]) << (8U * i);
    }
    pos += 1 + size;

    switch (type) {
      case ItemType::main: {
        if (tag == 0x8 || tag == 0x9 || tag == 0xB) {  // Input, Output, Feature
          const ReportKind kind = tag == 0x8   ? ReportKind::input
                                  : tag == 0x9 ? ReportKind::output
                                               : ReportKind::feature;
          const char* name = tag == 0x8 ? "Input" : tag == 0x9 ? "Output" : "Feature";
          if (g.report_size == 0) {
            return Error{ErrorCode::parse, at(item_at) + ": " + name + " item with Report Size 0"};
          }
          if (g.report_size > kMaxValueBits) {
            return Error{ErrorCode::parse, at(item_at) + ": " + name + " item with Report Size " +
                                               std::to_string(g.report_size) + " (at most " +
                                               std::to_string(kMaxValueBits) + " bits)"};
          }
          if (locals.pending_min) {
            return Error{ErrorCode::parse,
                         at(locals.pending_min_offset) + ": Usage Minimum without a Usage Maximum"};
          }
          ReportField f;
          f.kind = kind;
          f.report_id = g.report_id;
          std::uint32_t& offset = offsets[static_cast<std::size_t>(kind)][g.report_id];
          f.bit_offset = offset;
          f.bit_size = g.report_size;
          f.count = g.report_count;
          f.flags = data;
          f.logical_min = g.logical_min;
          f.logical_max = g.logical_max;
          // Logical Maximum 0xFF meant as 255 with a non-negative minimum
          // (a common descriptor error) reads as -1 signed: take it unsigned.
          if (f.logical_min >= 0 && f.logical_max < 0) {
            f.logical_max = g.logical_max_raw;
          }
          f.unit_exponent = g.unit_exponent;
          f.unit = g.unit;
          for (const LocalUsage& u : locals.usages) {
            f.usages.push_back({resolve(u.first, u.first_extended, g.usage_page),
                                resolve(u.last, u.last_extended, g.usage_page)});
          }
          f.collection = open.empty() ? std::nullopt : std::optional<std::size_t>(open.back());
          f.descriptor_offset = item_at;
          const std::uint64_t end =
              static_cast<std::uint64_t>(offset) + static_cast<std::uint64_t>(f.bit_size) * f.count;
          if (end > kMaxReportBytes * 8) {
            return Error{ErrorCode::parse, at(item_at) + ": " + name + " item makes report " +
                                               std::to_string(g.report_id) + " longer than " +
                                               std::to_string(kMaxReportBytes) + " bytes"};
          }
          offset = static_cast<std::uint32_t>(end);
          d.fields.push_back(std::move(f));
        } else if (tag == 0xA) {  // Collection
          if (open.size() >= kMaxCollectionDepth) {
            return Error{ErrorCode::parse, at(item_at) + ": collections nested deeper than " +
                                               std::to_string(kMaxCollectionDepth)};
          }
          Collection c;
          c.type = static_cast<std::uint8_t>(data & 0xFFU);
          if (!locals.usages.empty()) {
            const LocalUsage& u = locals.usages.front();
            c.usage = resolve(u.first, u.first_extended, g.usage_page);
          }
          c.parent = open.empty() ? std::nullopt : std::optional<std::size_t>(open.back());
          c.descriptor_offset = item_at;
          open.push_back(d.collections.size());
          d.collections.push_back(c);
        } else if (tag == 0xC) {  // End Collection
          if (open.empty()) {
            return Error{ErrorCode::parse,
                         at(item_at) + ": End Collection without an open Collection"};
          }
          open.pop_back();
        } else {
          return Error{ErrorCode::parse, at(item_at) + ": unknown main item tag " + hex(tag, 1) +
                                             " (prefix " + hex(prefix, 2) + ")"};
        }
        locals = Locals{};
        break;
      }
      case ItemType::global:
        switch (tag) {
          case 0x0:
            g.usage_page = static_cast<std::uint16_t>(data & 0xFFFFU);
            break;
          case 0x1:
            g.logical_min = sign_extend(data, size);
            break;
          case 0x2:
            g.logical_max = sign_extend(data, size);
            g.logical_max_raw = data;
            g.logical_max_size = size;
            break;
          case 0x3:
          case 0x4:
            break;  // physical minimum / maximum: not needed
          case 0x5:
            g.unit_exponent = unit_exponent_of(data);
            break;
          case 0x6:
            g.unit = data;
            break;
          case 0x7:
            g.report_size = data;
            break;
          case 0x8:
            if (data == 0 || data > 255) {
              return Error{ErrorCode::parse, at(item_at) + ": Report ID " + std::to_string(data) +
                                                 " (must be 1..255)"};
            }
            g.report_id = static_cast<std::uint8_t>(data);
            d.uses_report_ids = true;
            break;
          case 0x9:
            g.report_count = data;
            break;
          case 0xA:
            if (pushed.size() >= kMaxPushDepth) {
              return Error{ErrorCode::parse, at(item_at) + ": Push nested deeper than " +
                                                 std::to_string(kMaxPushDepth)};
            }
            pushed.push_back(g);
            break;
          case 0xB:
            if (pushed.empty()) {
              return Error{ErrorCode::parse, at(item_at) + ": Pop without a Push"};
            }
            g = pushed.back();
            pushed.pop_back();
            break;
          default:
            return Error{ErrorCode::parse, at(item_at) + ": reserved global item tag " +
                                               hex(tag, 1) + " (prefix " + hex(prefix, 2) + ")"};
        }
        break;
      case ItemType::local: {
        const bool extended = size == 4;
        switch (tag) {
          case 0x0:  // Usage
            locals.usages.push_back({data, extended, data, extended});
            break;
          case 0x1:  // Usage Minimum
            locals.pending_min = std::make_pair(data, extended);
            locals.pending_min_offset = item_at;
            break;
          case 0x2: {  // Usage Maximum
            if (!locals.pending_min) {
              return Error{ErrorCode::parse,
                           at(item_at) + ": Usage Maximum without a Usage Minimum"};
            }
            const auto [min, min_extended] = *locals.pending_min;
            const std::uint32_t lo = min_extended ? min : (min & 0xFFFFU);
            const std::uint32_t hi = extended ? data : (data & 0xFFFFU);
            if ((min_extended ? usage_id_of(lo) : lo) > (extended ? usage_id_of(hi) : hi)) {
              return Error{ErrorCode::parse, at(item_at) + ": Usage Maximum " + hex(data, 4) +
                                                 " below its Usage Minimum " + hex(min, 4)};
            }
            // A range keeps the page of its minimum.
            const std::uint32_t last =
                min_extended ? (lo & 0xFFFF0000U) | (hi & 0xFFFFU) : (hi & 0xFFFFU);
            locals.usages.push_back({lo, min_extended, last, min_extended});
            locals.pending_min.reset();
            break;
          }
          default:
            break;  // designators, strings, delimiters: not needed
        }
        break;
      }
      case ItemType::reserved:
        return Error{ErrorCode::parse,
                     at(item_at) + ": item of the reserved type 3 (prefix " + hex(prefix, 2) + ")"};
    }
  }
  if (!open.empty()) {
    return Error{ErrorCode::parse, at(d.collections[open.back()].descriptor_offset) +
                                       ": Collection never closed (missing End Collection)"};
  }
  if (d.uses_report_ids) {
    for (const ReportField& f : d.fields) {
      if (f.report_id == 0) {
        return Error{ErrorCode::parse, at(f.descriptor_offset) +
                                           ": main item before the first Report ID in a "
                                           "descriptor that numbers its reports"};
      }
    }
  }
  return d;
}

// Sensors page: the Device Orientation quaternion --------------------------------

std::optional<std::int64_t> extract_value(std::span<const std::uint8_t> data,
                                          const ValueLocation& loc) noexcept {
  if (loc.bit_size == 0 || loc.bit_size > 32) {
    return std::nullopt;
  }
  const std::uint64_t end_bit = static_cast<std::uint64_t>(loc.bit_offset) + loc.bit_size;
  if ((end_bit + 7) / 8 > data.size()) {
    return std::nullopt;
  }
  // HID 8.4: fields are packed little-endian from bit 0 of byte 0.
  const std::size_t first = loc.bit_offset / 8;
  const auto last = static_cast<std::size_t>((end_bit - 1) / 8);
  std::uint64_t word = 0;
  for (std::size_t i = last + 1; i-- > first;) {
    word = (word << 8U) | data[i];
  }
  word >>= (loc.bit_offset % 8);
  const std::uint64_t mask = (std::uint64_t{1} << loc.bit_size) - 1;
  word &= mask;
  if (loc.is_signed && (word >> (loc.bit_size - 1)) != 0) {
    return static_cast<std::int64_t>(word) - static_cast<std::int64_t>(mask) - 1;
  }
  return static_cast<std::int64_t>(word);
}

Result<OrientationLayout> find_orientation_layout(const ReportDescriptor& d) {
  const std::uint32_t orientation = usage(kSensorsPage, kDeviceOrientation);
  std::optional<std::size_t> coll;
  for (std::size_t i = 0; i < d.collections.size(); ++i) {
    if (d.collections[i].usage == orientation) {
      coll = i;
      break;
    }
  }
  if (!coll) {
    return Error{ErrorCode::not_found,
                 "HID report descriptor has no Device Orientation collection (usage 0x20:0x008A)"};
  }
  const std::string where = "the Device Orientation collection at HID report descriptor byte " +
                            std::to_string(d.collections[*coll].descriptor_offset);
  const auto inside = [&](const ReportField& f) {
    return f.collection && d.is_within(*f.collection, *coll);
  };

  OrientationLayout layout;
  layout.uses_report_ids = d.uses_report_ids;
  layout.collection_offset = d.collections[*coll].descriptor_offset;
  std::vector<std::pair<ValueLocation, const ReportField*>> values;
  std::vector<std::uint32_t> modified;
  for (const ReportField& f : d.fields) {
    if (f.kind != ReportKind::input || f.is_constant() || !f.is_variable() || !inside(f)) {
      continue;
    }
    for (std::uint32_t i = 0; i < f.count; ++i) {
      const std::optional<std::uint32_t> u = f.usage_at(i);
      if (!u || usage_page_of(*u) != kSensorsPage ||
          sensor_field_base(usage_id_of(*u)) != kOrientationQuaternion) {
        continue;
      }
      if (sensor_field_modifier(usage_id_of(*u)) != 0) {
        modified.push_back(*u);
        continue;
      }
      values.push_back(
          {{f.bit_offset + i * f.bit_size, f.bit_size, f.is_signed(), f.logical_min}, &f});
    }
  }
  if (values.empty()) {
    std::string note;
    if (!modified.empty()) {
      note = " (only the modified usage " + usage_text(modified.front()) +
             ", a property rather than the value)";
    }
    return Error{
        ErrorCode::not_found,
        where + " has no input field with usage 0x20:0x0483 (orientation quaternion)" + note};
  }
  if (values.size() != 4) {
    return Error{ErrorCode::out_of_range,
                 where + " has " + std::to_string(values.size()) +
                     " quaternion value(s) (usage 0x20:0x0483); expected 4 (x, y, z, w)"};
  }
  const ReportField& first = *values.front().second;
  for (std::size_t k = 0; k < 4; ++k) {
    const ReportField& f = *values[k].second;
    if (f.report_id != first.report_id) {
      return Error{ErrorCode::unsupported,
                   where + ": the quaternion values are split over reports " +
                       std::to_string(first.report_id) + " and " + std::to_string(f.report_id)};
    }
    if (f.bit_size > 32) {
      return Error{ErrorCode::unsupported, where + ": quaternion values of " +
                                               std::to_string(f.bit_size) +
                                               " bits (at most 32 supported)"};
    }
    if (f.unit_exponent != first.unit_exponent) {
      return Error{ErrorCode::unsupported,
                   where + ": the quaternion values have different unit exponents"};
    }
    layout.quaternion_xyzw[k] = values[k].first;
  }
  layout.report_id = first.report_id;
  layout.report_bytes =
      d.report_bytes(ReportKind::input, first.report_id) + (d.uses_report_ids ? 1 : 0);
  layout.unit_exponent = first.unit_exponent;
  layout.scale = 1.0;
  for (int e = 0; e < std::abs(layout.unit_exponent); ++e) {
    layout.scale *= 10.0;
  }
  if (layout.unit_exponent < 0) {
    layout.scale = 1.0 / layout.scale;
  }

  // Sensor State: a variable value with usage 0x0201, or an array of
  // selectors inside a logical collection with that usage.
  const std::uint32_t state_usage = usage(kSensorsPage, kSensorState);
  for (const ReportField& f : d.fields) {
    if (layout.sensor_state) {
      break;
    }
    if (f.kind != ReportKind::input || f.is_constant() || !inside(f) ||
        f.report_id != layout.report_id || f.bit_size > 32 || f.count == 0) {
      continue;
    }
    if (f.is_variable()) {
      for (std::uint32_t i = 0; i < f.count; ++i) {
        if (f.usage_at(i) == state_usage) {
          layout.sensor_state = ValueLocation{f.bit_offset + i * f.bit_size, f.bit_size,
                                              f.is_signed(), f.logical_min};
          break;
        }
      }
    } else if (f.collection && d.collections[*f.collection].usage == state_usage &&
               f.usage_count() <= 64) {
      layout.sensor_state = ValueLocation{f.bit_offset, f.bit_size, f.is_signed(), f.logical_min};
      for (std::uint64_t i = 0; i < f.usage_count(); ++i) {
        layout.sensor_state_selectors.push_back(usage_id_of(*f.usage_at(i)));
      }
    }
  }

  // Report Interval property (a feature); milliseconds unless the Unit says
  // seconds (SI linear, time exponent 1: 0x1001).
  const std::uint32_t interval_usage = usage(kSensorsPage, kReportInterval);
  for (const ReportField& f : d.fields) {
    if (f.kind != ReportKind::feature || !f.is_variable() || !inside(f) || f.bit_size > 32) {
      continue;
    }
    bool found = false;
    for (std::uint32_t i = 0; i < f.count && !found; ++i) {
      if (f.usage_at(i) == interval_usage) {
        layout.report_interval =
            ValueLocation{f.bit_offset + i * f.bit_size, f.bit_size, f.is_signed(), f.logical_min};
        layout.report_interval_report_id = f.report_id;
        layout.report_interval_report_bytes =
            d.report_bytes(ReportKind::feature, f.report_id) + (d.uses_report_ids ? 1 : 0);
        double scale = f.unit == 0x1001U ? 1.0 : 0.001;
        for (int e = 0; e < std::abs(f.unit_exponent); ++e) {
          scale = f.unit_exponent > 0 ? scale * 10.0 : scale / 10.0;
        }
        layout.report_interval_scale_s = scale;
        found = true;
      }
    }
    if (found) {
      break;
    }
  }
  return layout;
}

ReportMatch decode_orientation_report(const OrientationLayout& layout,
                                      std::span<const std::uint8_t> report,
                                      OrientationReading& reading) noexcept {
  std::span<const std::uint8_t> data = report;
  if (layout.uses_report_ids) {
    if (report.empty()) {
      return ReportMatch::too_short;
    }
    if (report[0] != layout.report_id) {
      return ReportMatch::other_report;
    }
    data = report.subspan(1);
  }
  for (std::size_t k = 0; k < 4; ++k) {
    const std::optional<std::int64_t> v = extract_value(data, layout.quaternion_xyzw[k]);
    if (!v) {
      return ReportMatch::too_short;
    }
    reading.raw_xyzw[k] = *v;
  }
  const auto scaled = [&](std::size_t k) {
    return static_cast<double>(reading.raw_xyzw[k]) * layout.scale;
  };
  reading.wxyz = {scaled(3), scaled(0), scaled(1), scaled(2)};
  reading.state.reset();
  if (layout.sensor_state) {
    const std::optional<std::int64_t> raw = extract_value(data, *layout.sensor_state);
    if (!raw) {
      return ReportMatch::too_short;
    }
    std::int64_t n = *raw;
    if (!layout.sensor_state_selectors.empty()) {
      const std::int64_t index = *raw - layout.sensor_state->logical_min;
      n = -1;
      if (index >= 0 && index < static_cast<std::int64_t>(layout.sensor_state_selectors.size())) {
        n = static_cast<std::int64_t>(
                layout.sensor_state_selectors[static_cast<std::size_t>(index)]) -
            kSensorStateSelectorBase;
      }
    }
    if (n >= 0 && n <= static_cast<std::int64_t>(SensorState::error)) {
      reading.state = static_cast<SensorState>(n);
    }
  }
  return ReportMatch::ok;
}

std::optional<double> decode_report_interval_s(const OrientationLayout& layout,
                                               std::span<const std::uint8_t> feature) noexcept {
  if (!layout.report_interval) {
    return std::nullopt;
  }
  std::span<const std::uint8_t> data = feature;
  if (layout.uses_report_ids) {
    if (feature.empty() || feature[0] != layout.report_interval_report_id) {
      return std::nullopt;
    }
    data = feature.subspan(1);
  }
  const std::optional<std::int64_t> v = extract_value(data, *layout.report_interval);
  if (!v) {
    return std::nullopt;
  }
  return static_cast<double>(*v) * layout.report_interval_scale_s;
}

}  // namespace swingspin::drivers::hid
