#pragma once
// Finding a USB-serial tracker: lists the USB devices whose vendor:product id is one of the
// configured ones (NdiSerialConfig::usb_ids, FTDI's FT232R by default) with libusb, and the tty
// each exposes (from sysfs), so `port: "auto"` in a device-set config works the first time a
// tracker is plugged in.

#include "core/usb_id.h"

#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::server {

struct UsbSerialDevice {
  UsbId id;
  int bus = 0;
  std::string port_path;  // sysfs name, e.g. "1-2.3"
  std::string tty;        // "/dev/ttyUSB0", or empty when no serial driver is bound
  std::string description;
};

// Every attached device matching one of `ids`. Never throws: a machine without USB (or without
// permission to enumerate it) gives an empty list, and `problem` says why when it is not null.
std::vector<UsbSerialDevice> FindUsbSerialDevices(const std::vector<UsbId>& ids,
                                                  std::string* problem = nullptr);

// The tty to open for `port: "auto"`. Throws IoError with a message that lists what was
// searched for and what was found (including matching devices without a tty).
std::string ResolveAutoSerialPort(const std::vector<UsbId>& ids);

}  // namespace ostnav::server
