#pragma once
// Makes the Device a device-set entry describes: an NDI tracker (server/devices/ndi/ndi_device.h)
// or the replay of a sequence file (server/devices/replay/replay_device.h).
//
//   for (const DeviceConfig& config : set.devices) devices.push_back(MakeDevice(config, set));

#include "core/device_set_config.h"
#include "server/devices/device.h"
#include "server/devices/ndi/ndi_device.h"

#include <memory>

namespace ostnav::server {

// Knobs of the devices that the config does not hold (tests shorten the NDI timeouts).
struct DeviceOptions {
  NdiDeviceOptions ndi;
};

// Throws what the device's constructor throws (a tool definition or recording that cannot be
// read, an NDI device without tools), each naming the device and the reason.
std::unique_ptr<Device> MakeDevice(const DeviceConfig& config, const DeviceSetConfig& set,
                                   const DeviceOptions& options = {});

}  // namespace ostnav::server
