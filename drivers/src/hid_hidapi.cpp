// HID devices through hidapi 0.13 (hidraw back end), with the 0.13 quirks
// worked around (see hid_sensor.hpp and docs/HARDWARE.md).
#include <fcntl.h>
#include <hidapi/hidapi.h>
#include <linux/hidraw.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <cwchar>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>

#include "swingspin/drivers/hid_sensor.hpp"

namespace swingspin::drivers {
namespace {

std::string narrow(const wchar_t* s) {
  std::string out;
  if (s == nullptr) {
    return out;
  }
  for (; *s != L'\0'; ++s) {
    // Descriptive strings: keep ASCII, mark the rest.
    out += (*s >= 0x20 && *s < 0x7F) ? static_cast<char>(*s) : '?';
  }
  return out;
}

Status init_hidapi() {
  static std::once_flag once;
  static int result = 0;
  std::call_once(once, [] { result = hid_init(); });
  if (result != 0) {
    return Error{ErrorCode::io, "hidapi: hid_init failed"};
  }
  return {};
}

// Frees an enumeration however the scope ends.
struct Enumeration {
  hid_device_info* head = nullptr;
  Enumeration() : head(hid_enumerate(0, 0)) {}
  Enumeration(const Enumeration&) = delete;
  Enumeration& operator=(const Enumeration&) = delete;
  Enumeration(Enumeration&&) = delete;
  Enumeration& operator=(Enumeration&&) = delete;
  ~Enumeration() {
    if (head != nullptr) {
      hid_free_enumeration(head);
    }
  }
};

class HidapiDevice final : public HidDevice {
 public:
  HidapiDevice(hid_device* device, std::string path) : device_(device), path_(std::move(path)) {}
  HidapiDevice(const HidapiDevice&) = delete;
  HidapiDevice& operator=(const HidapiDevice&) = delete;
  HidapiDevice(HidapiDevice&&) = delete;
  HidapiDevice& operator=(HidapiDevice&&) = delete;
  ~HidapiDevice() override { hid_close(device_); }

  int read_report(std::span<std::uint8_t> buf, int timeout_ms) noexcept override {
    return hid_read_timeout(device_, buf.data(), buf.size(), timeout_ms);
  }
  int get_feature_report(std::span<std::uint8_t> buf) noexcept override {
    return hid_get_feature_report(device_, buf.data(), buf.size());
  }
  Result<std::vector<std::uint8_t>> report_descriptor() override {
    return read_hidraw_report_descriptor(path_);
  }
  [[nodiscard]] const std::string& path() const noexcept override { return path_; }

 private:
  hid_device* device_;
  std::string path_;
};

Result<std::vector<std::uint8_t>> descriptor_by_ioctl(const std::string& path) {
  const int fd =
      ::open(path.c_str(), O_RDONLY | O_CLOEXEC);  // NOLINT(cppcoreguidelines-pro-type-vararg)
  if (fd < 0) {
    return Error{ErrorCode::io,
                 "cannot open " + path + " for its report descriptor: " + std::strerror(errno)};
  }
  int size = 0;
  hidraw_report_descriptor desc{};
  std::vector<std::uint8_t> out;
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg)
  if (ioctl(fd, HIDIOCGRDESCSIZE, &size) < 0 || size < 0 || size > HID_MAX_DESCRIPTOR_SIZE) {
    const int e = errno;
    ::close(fd);
    return Error{ErrorCode::io, path + ": HIDIOCGRDESCSIZE failed: " + std::strerror(e)};
  }
  desc.size = static_cast<std::uint32_t>(size);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg)
  if (ioctl(fd, HIDIOCGRDESC, &desc) < 0) {
    const int e = errno;
    ::close(fd);
    return Error{ErrorCode::io, path + ": HIDIOCGRDESC failed: " + std::strerror(e)};
  }
  ::close(fd);
  out.assign(std::begin(desc.value), std::begin(desc.value) + size);
  return out;
}

}  // namespace

std::optional<std::string> hidraw_sysfs_descriptor_path(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  constexpr std::string_view kPrefix = "hidraw";
  if (base.size() <= kPrefix.size() || base.compare(0, kPrefix.size(), kPrefix) != 0) {
    return std::nullopt;
  }
  for (std::size_t i = kPrefix.size(); i < base.size(); ++i) {
    if (base[i] < '0' || base[i] > '9') {
      return std::nullopt;
    }
  }
  return "/sys/class/hidraw/" + base + "/device/report_descriptor";
}

Result<std::vector<std::uint8_t>> read_hidraw_report_descriptor(const std::string& path) {
  if (const std::optional<std::string> sysfs = hidraw_sysfs_descriptor_path(path)) {
    std::ifstream in(*sysfs, std::ios::binary);
    if (in) {
      std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                      std::istreambuf_iterator<char>());
      if (!in.bad() && !bytes.empty()) {
        return bytes;
      }
    }
  }
  return descriptor_by_ioctl(path);
}

Result<std::vector<HidSensorInfo>> list_hid_sensors() {
  if (Status ok = init_hidapi(); !ok) {
    return ok.error();
  }
  std::vector<HidSensorInfo> out;
  const Enumeration e;  // NULL head: no devices
  for (const hid_device_info* d = e.head; d != nullptr; d = d->next) {
    if (d->usage_page != hid::kSensorsPage || d->path == nullptr) {
      continue;
    }
    const std::string path = d->path;
    bool listed = false;
    for (const HidSensorInfo& s : out) {
      listed = listed || s.path == path;
    }
    if (listed) {
      continue;
    }
    HidSensorInfo info;
    info.path = path;
    info.vendor_id = d->vendor_id;
    info.product_id = d->product_id;
    info.serial_number = narrow(d->serial_number);
    info.manufacturer = narrow(d->manufacturer_string);
    info.product = narrow(d->product_string);
    info.usage_page = d->usage_page;
    info.usage = d->usage;
    info.interface_number = d->interface_number;
    if (Result<std::vector<std::uint8_t>> bytes = read_hidraw_report_descriptor(path)) {
      if (Result<hid::ReportDescriptor> desc = hid::parse_report_descriptor(*bytes)) {
        info.has_orientation_quaternion = hid::find_orientation_layout(*desc).has_value();
      }
    }
    if (info.usage == hid::kDeviceOrientation || info.has_orientation_quaternion) {
      out.push_back(std::move(info));
    }
  }
  return out;
}

Result<std::unique_ptr<HidDevice>> open_hid_device(const std::string& path) {
  if (Status ok = init_hidapi(); !ok) {
    return ok.error();
  }
  bool listed = false;
  {
    const Enumeration e;
    for (const hid_device_info* d = e.head; d != nullptr && !listed; d = d->next) {
      listed = d->path != nullptr && path == d->path;
    }
  }
  if (!listed) {
    return Error{ErrorCode::not_found,
                 "HID device " + path +
                     " is not among the devices hid_enumerate lists (hidapi 0.13 crashes opening "
                     "other paths); `swingspin devices` shows the HID sensors present"};
  }
  hid_device* device = hid_open_path(path.c_str());
  if (device == nullptr) {
    return Error{ErrorCode::io, "cannot open HID device " + path +
                                    " (permissions? a udev rule giving the user access to "
                                    "/dev/hidraw* is in the README)"};
  }
  return std::unique_ptr<HidDevice>(std::make_unique<HidapiDevice>(device, path));
}

HidDeviceOpener hid_device_opener(std::string path) {
  return [path = std::move(path)] { return open_hid_device(path); };
}

}  // namespace swingspin::drivers
