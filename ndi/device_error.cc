#include "ndi/device_error.h"

#include <cstdio>

namespace ostnav::ndi {

namespace {

struct CodeText {
  int code;
  std::string_view text;
};

// API Guide §6.1; codes not listed are reserved.
constexpr CodeText kErrors[] = {
    {0x01, "invalid command"},
    {0x02, "command too long"},
    {0x03, "command too short"},
    {0x04, "CRC in command does not match"},
    {0x05, "command timed out"},
    {0x06, "bad COMM parameters"},
    {0x07, "wrong number of parameters"},
    {0x08, "invalid port handle"},
    {0x09, "invalid mode or priority"},
    {0x0A, "invalid LED"},
    {0x0B, "invalid LED state"},
    {0x0C, "command not valid in the current mode"},
    {0x0D, "no tool assigned to the port handle"},
    {0x0E, "port handle not initialized"},
    {0x0F, "port handle not enabled"},
    {0x10, "system not initialized"},
    {0x11, "unable to stop tracking"},
    {0x12, "unable to start tracking"},
    {0x13, "tool or SROM fault, unable to initialize"},
    {0x14, "invalid Position Sensor characterization parameters"},
    {0x15, "unable to initialize the system"},
    {0x16, "unable to start Diagnostic mode"},
    {0x17, "unable to stop Diagnostic mode"},
    {0x19, "unable to read firmware version"},
    {0x1A, "internal system error (too much IR, processing exception)"},
    {0x1C, "unable to set marker activation signature"},
    {0x1D, "unable to find SROM IDs"},
    {0x1E, "unable to read SROM"},
    {0x1F, "unable to write SROM"},
    {0x20, "unable to select SROM"},
    {0x21, "unable to test tool current"},
    {0x22, "enabled tools not supported by the selected volume"},
    {0x23, "parameter out of range"},
    {0x24, "unable to select volume"},
    {0x25, "unable to determine supported features"},
    {0x28, "too many tools enabled, or they need too many frames"},
    {0x2A, "heap full"},
    {0x2B, "port handle not allocated"},
    {0x2C, "port handle has become unoccupied"},
    {0x2D, "all handles allocated"},
    {0x2E, "incompatible firmware versions"},
    {0x2F, "invalid port description"},
    {0x30, "port already has a handle"},
    {0x31, "invalid input or output state"},
    {0x32, "invalid operation for this device"},
    {0x33, "feature not available"},
    {0x34, "user parameter does not exist"},
    {0x35, "invalid value type"},
    {0x36, "value out of range"},
    {0x37, "array index out of range"},
    {0x38, "wrong parameter size"},
    {0x39, "permission denied (read-only)"},
    {0x3B, "file not found"},
    {0x3C, "file write error"},
    {0x40, "tool definition file error (bad CRC or invalid format)"},
    {0x41, "tool characteristics not supported (markers, faces or groups)"},
    {0x42, "device not present"},
    {0xA2, "GPIO access on the sync port failed"},
};

}  // namespace

std::string_view DeviceErrorDescription(int code) {
  for (const CodeText& entry : kErrors) {
    if (entry.code == code) return entry.text;
  }
  if (code > 0 && code <= 0xFF) return "reserved";
  return "unknown error code";
}

std::string DescribeDeviceError(int code) {
  char word[16];
  std::snprintf(word, sizeof word, "ERROR%02X", static_cast<unsigned>(code) & 0xFFu);
  return std::string(word) + ": " + std::string(DeviceErrorDescription(code));
}

std::string DeviceErrorWord(DeviceError error) {
  char word[16];
  std::snprintf(word, sizeof word, "ERROR%02X", static_cast<unsigned>(error));
  return word;
}

std::string_view DeviceWarningDescription(int code) {
  switch (code) {
    case 0x00:
      return "non-fatal tool error (e.g. a burnt-out marker)";
    case 0x02:
      return "the unique-geometry tool breaks the geometry constraints";
    case 0x03:
      return "the tool conflicts with a tool already enabled";
    case 0x04:
      return "the tool breaks the geometry constraints and conflicts with an enabled tool";
    case 0x05:
      return "the default marker wavelength was chosen";
    default:
      return "unknown warning code";
  }
}

}  // namespace ostnav::ndi
