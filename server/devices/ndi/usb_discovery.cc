#include "server/devices/ndi/usb_discovery.h"

#include "core/byte_stream.h"

#include <libusb.h>

#include <filesystem>

namespace ostnav::server {
namespace fs = std::filesystem;
namespace {

// sysfs puts the tty of an interface under <port>:<config>.<interface>/ttyUSBn (usb-serial
// drivers such as ftdi_sio) or <port>:<config>.<interface>/tty/ttyACMn (cdc_acm).
std::string TtyForPort(const std::string& port_path) {
  std::error_code ec;
  const fs::path devices = "/sys/bus/usb/devices";
  for (const auto& entry : fs::directory_iterator(devices, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(port_path + ":", 0) != 0) continue;
    for (const auto& child : fs::directory_iterator(entry.path(), ec)) {
      const std::string child_name = child.path().filename().string();
      if (child_name.rfind("ttyUSB", 0) == 0) return "/dev/" + child_name;
      if (child_name == "tty") {
        for (const auto& tty : fs::directory_iterator(child.path(), ec)) {
          return "/dev/" + tty.path().filename().string();
        }
      }
    }
  }
  return {};
}

}  // namespace

std::vector<UsbSerialDevice> FindUsbSerialDevices(const std::vector<UsbId>& ids,
                                                  std::string* problem) {
  std::vector<UsbSerialDevice> found;
  libusb_context* context = nullptr;
  if (const int rc = libusb_init(&context); rc != 0) {
    if (problem) *problem = std::string("libusb cannot start: ") + libusb_strerror(rc);
    return found;
  }
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(context, &list);
  if (count < 0) {
    if (problem) {
      *problem =
          std::string("cannot list USB devices: ") + libusb_strerror(static_cast<int>(count));
    }
    libusb_exit(context);
    return found;
  }
  for (ssize_t i = 0; i < count; ++i) {
    libusb_device_descriptor descriptor{};
    if (libusb_get_device_descriptor(list[i], &descriptor) != 0) continue;
    for (const UsbId& id : ids) {
      if (descriptor.idVendor != id.vendor || descriptor.idProduct != id.product) continue;
      UsbSerialDevice device;
      device.id = id;
      device.bus = libusb_get_bus_number(list[i]);
      std::uint8_t ports[8];
      const int depth = libusb_get_port_numbers(list[i], ports, sizeof(ports));
      device.port_path = std::to_string(device.bus) + "-";
      for (int p = 0; p < depth; ++p) {
        if (p > 0) device.port_path += '.';
        device.port_path += std::to_string(ports[p]);
      }
      device.tty = TtyForPort(device.port_path);
      device.description =
          ToString(id) + " on bus " + std::to_string(device.bus) + " port " + device.port_path +
          (device.tty.empty() ? " (no tty: is a serial driver loaded?)" : " -> " + device.tty);
      found.push_back(device);
    }
  }
  libusb_free_device_list(list, 1);
  libusb_exit(context);
  return found;
}

std::string ResolveAutoSerialPort(const std::vector<UsbId>& ids) {
  std::string problem;
  const std::vector<UsbSerialDevice> devices = FindUsbSerialDevices(ids, &problem);
  std::string wanted;
  for (const UsbId& id : ids) {
    if (!wanted.empty()) wanted += ", ";
    wanted += ToString(id);
  }
  for (const UsbSerialDevice& device : devices) {
    if (!device.tty.empty()) return device.tty;
  }
  std::string message = "no USB-serial tracker found (looked for " + wanted + ")";
  if (!problem.empty()) message += ": " + problem;
  for (const UsbSerialDevice& device : devices) message += "; found " + device.description;
  message +=
      ". Check the cable and power, or give the port explicitly (e.g. \"port\": "
      "\"/dev/ttyUSB0\") or the adapter's id in usb_ids.";
  throw IoError(message);
}

}  // namespace ostnav::server
