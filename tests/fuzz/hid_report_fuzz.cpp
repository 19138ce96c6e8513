// HID report descriptors and reports (hid_descriptor.hpp; HID 1.11 and the
// HID Usage Tables' sensor page) from any bytes: the first part is parsed
// as a report descriptor, and when it describes a Device Orientation
// sensor, the rest as its input and feature reports. A value read from a
// report lies inside the report and within its field's bits; a decoded
// quaternion is the raw values times the layout's scale; a report interval
// is finite (the sensor takes it only within 0..60 s).
#include <cmath>
#include <cstdint>

#include "fuzz_input.hpp"
#include "swingspin/drivers/hid_descriptor.hpp"

namespace hid = swingspin::drivers::hid;
using swingspin::fuzz::FuzzInput;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  const auto report_bytes = in.integer<std::size_t>(0, 96);
  // The report is the back, the descriptor what lies between.
  const auto reports = in.bytes(report_bytes);
  const auto descriptor = in.rest();
  auto parsed = hid::parse_report_descriptor(descriptor);
  if (!parsed) {
    return 0;
  }
  for (const hid::ReportField& f : parsed->fields) {
    FUZZ_CHECK(f.bit_size >= 1 && f.bit_size <= 256, "report size %u", f.bit_size);
    static_cast<void>(f.usage_count());
    static_cast<void>(f.usage_at(0));
  }
  for (std::size_t i = 0; i < parsed->collections.size(); ++i) {
    if (const auto& parent = parsed->collections[i].parent) {
      FUZZ_CHECK(*parent < i, "collection %zu inside %zu", i, *parent);
    }
  }
  auto layout = hid::find_orientation_layout(*parsed);
  if (!layout) {
    return 0;
  }
  for (const hid::ValueLocation& loc : layout->quaternion_xyzw) {
    FUZZ_CHECK(loc.bit_size >= 1 && loc.bit_size <= 32, "bit size %u", loc.bit_size);
    if (const auto v = hid::extract_value(reports, loc)) {
      FUZZ_CHECK(loc.bit_offset + loc.bit_size <= reports.size() * 8, "read past the report");
      if (!loc.is_signed && loc.bit_size < 63) {
        FUZZ_CHECK(*v >= 0 && *v < (std::int64_t{1} << loc.bit_size), "value %lld",
                   static_cast<long long>(*v));
      }
    }
  }
  hid::OrientationReading reading;
  const hid::ReportMatch match = hid::decode_orientation_report(*layout, reports, reading);
  if (match == hid::ReportMatch::ok) {
    // wxyz are xyzw scaled.
    for (std::size_t i = 0; i < 4; ++i) {
      const double expected = static_cast<double>(reading.raw_xyzw[(i + 3) % 4]) * layout->scale;
      FUZZ_CHECK(
          reading.wxyz[i] == expected || (std::isnan(reading.wxyz[i]) && std::isnan(expected)),
          "component %zu", i);
    }
  }
  if (const auto interval = hid::decode_report_interval_s(*layout, reports)) {
    FUZZ_CHECK(std::isfinite(*interval), "interval %.17g", *interval);
  }
  return 0;
}
